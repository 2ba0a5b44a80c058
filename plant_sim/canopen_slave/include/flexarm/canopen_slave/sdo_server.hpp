// The SDO server of one emulated node (slave side, CiA 301 7.2.4.3 expedited transfers)
// over its object dictionary (object_dictionary.hpp). Only the emulated nodes
// (plant_sim/nodes) and tests use it; the master's client is hal/sdo.hpp.
#pragma once

#include <optional>

#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/sdo.hpp"

namespace flexarm::slave {

/// SDO server of one node.
class SdoServer {
 public:
  explicit SdoServer(od::Dictionary& dict) : dict_(dict) {}
  /// The response to a received frame, if it is a request to this server. Malformed
  /// requests are counted; unknown command specifiers are answered with an abort.
  std::optional<hal::CanFrame> handle(const hal::CanFrame& rx);
  [[nodiscard]] const hal::canopen::RxStats& stats() const { return stats_; }

 private:
  od::Dictionary& dict_;
  hal::canopen::RxStats stats_{};
};

}  // namespace flexarm::slave
