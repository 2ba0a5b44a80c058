// libFuzzer target for the CAN frame decoders, the SDO server and the master's dispatch.
// Input: byte 0-1 id (11 bit + 1 rtr bit), byte 2 len, rest payload.
#include <cstddef>
#include <cstdint>

#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/sdo.hpp"

namespace co = flexarm::hal::canopen;
namespace pdo = flexarm::hal::pdo;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  flexarm::hal::CanFrame f{};
  f.id = static_cast<std::uint32_t>(data[0] | ((data[1] & 0x0F) << 8));
  f.rtr = (data[1] & 0x10) != 0;
  f.len = static_cast<std::uint8_t>(data[2] % 65);
  f.fd = f.len > 8;
  for (std::size_t i = 3; i < size && i - 3 < f.data.size(); ++i) f.data[i - 3] = data[i];
  const auto node = static_cast<co::NodeId>(f.id & 0x7F);
  co::NmtMessage nmt{};
  co::Sync sync{};
  co::Heartbeat hb{};
  co::Emcy emcy{};
  pdo::TorqueCommand tc{};
  pdo::Control ctl{};
  pdo::Feedback fb{};
  pdo::Status st{};
  pdo::Deflection dfl{};
  flexarm::hal::sdo::Message sm{};
  (void)co::decode_nmt(f, nmt);
  (void)co::decode_sync(f, sync);
  (void)co::decode_heartbeat(f, hb);
  (void)co::decode_emcy(f, emcy);
  (void)pdo::decode(f, node, tc);
  (void)pdo::decode(f, node, ctl);
  (void)pdo::decode(f, node, fb);
  (void)pdo::decode(f, node, st);
  (void)pdo::decode(f, node, dfl);
  (void)flexarm::hal::sdo::decode(f, node, true, sm);
  static flexarm::slave::od::Dictionary dict{flexarm::slave::od::drive_entries(), 1};
  static flexarm::slave::SdoServer server{dict};
  (void)server.handle(f);
  static flexarm::hal::ManualClock clock;
  static flexarm::hal::MemoryCanPort<16> port{clock};
  static co::Master master{port};
  clock.advance_ns(100'000);
  port.inject(f);
  master.receive();
  master.send_sync(clock.now_ns());
  master.send_commands(clock.now_ns());
  while (port.take_tx()) {
  }
  return 0;
}
