// The SDO server of an emulated node (see sdo_server.hpp).
#include "flexarm/canopen_slave/sdo_server.hpp"

#include "flexarm/hal/bytes.hpp"

namespace flexarm::slave {

namespace canopen = hal::canopen;
using canopen::DecodeStatus;
using hal::sdo::decode;
using hal::sdo::encode;
using hal::sdo::Kind;
using hal::sdo::Message;
namespace abort_code = hal::sdo::abort_code;
namespace le = hal::le;

std::optional<hal::CanFrame> SdoServer::handle(const hal::CanFrame& rx) {
  const canopen::NodeId node = dict_.node();
  Message req{};
  const DecodeStatus st = decode(rx, node, true, req);
  canopen::count(stats_, st);
  if (st == DecodeStatus::kWrongId || st == DecodeStatus::kWrongLen || st == DecodeStatus::kRtr) {
    return std::nullopt;  // not ours, or too malformed to answer
  }
  Message resp{};
  resp.index = le::get_u16(&rx.data[1]);
  resp.sub = rx.data[3];
  if (st == DecodeStatus::kOutOfRange) {
    resp.kind = Kind::kAbort;
    resp.data = abort_code::kCommandSpecifier;
    return encode(node, false, resp);
  }
  switch (req.kind) {
    case Kind::kAbort: return std::nullopt;  // client aborted: nothing to answer
    case Kind::kUploadRequest: {
      std::uint32_t raw = 0;
      std::uint8_t size = 0;
      const std::uint32_t ac = dict_.read(req.index, req.sub, raw, size);
      resp.kind = ac == 0 ? Kind::kUploadResponse : Kind::kAbort;
      resp.data = ac == 0 ? raw : ac;
      resp.size = size;
      return encode(node, false, resp);
    }
    case Kind::kDownloadRequest: {
      const std::uint32_t ac = dict_.write(req.index, req.sub, req.data, req.size);
      resp.kind = ac == 0 ? Kind::kDownloadResponse : Kind::kAbort;
      resp.data = ac;
      return encode(node, false, resp);
    }
    default: break;
  }
  return std::nullopt;
}

}  // namespace flexarm::slave
