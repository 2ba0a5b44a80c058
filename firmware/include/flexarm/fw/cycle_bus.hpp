// What fw::BasicCycle needs of the bus: the concept CycleBus, and the node table
// (hal::canopen::kNodes) walked at compile time. Models: hal::canopen::Master over any
// hal::CanPort (the board's, SocketCAN in flexarm-ctl, the emulated nodes' memory port in
// flexarm-sim --transport canopen and the tests), and the minimal model of
// tests/unit/cycle/cycle_bus_test.cpp (no frames at all).
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "flexarm/fw/types.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/joint_drive.hpp"

namespace flexarm::fw {

/// The bus of one cycle: SYNC, receive, the devices of the node table, the command batch,
/// and what the monitors compare (foreign masters, frames of the nodes, the port's state).
template <class B>
concept CycleBus = requires(B& b, const B& cb, std::size_t i, std::uint64_t t_ns) {
  requires hal::JointDrive<std::remove_cvref_t<decltype(b.drive(i))>>;
  requires hal::StrainGauge<std::remove_cvref_t<decltype(b.gauge())>>;
  { cb.drive(i) } -> std::same_as<const std::remove_cvref_t<decltype(b.drive(i))>&>;
  { cb.gauge() } -> std::same_as<const std::remove_cvref_t<decltype(b.gauge())>&>;
  /// SYNC (when due at t_ns on the period grid) and the master heartbeat (when due), one
  /// batch: frames accepted; sync_sent(): a SYNC went out; last_batch_size(): frames built.
  { b.send_sync(t_ns) } -> std::convertible_to<std::size_t>;
  { cb.sync_sent() } -> std::same_as<bool>;
  { cb.last_batch_size() } -> std::convertible_to<std::size_t>;
  /// Drain the port into the devices: frames received.
  { b.receive() } -> std::convertible_to<std::size_t>;
  /// The drives' commands (target torque, controlword when due), one batch: frames accepted.
  { b.send_commands(t_ns) } -> std::convertible_to<std::size_t>;
  /// Frames a device claimed (proof the nodes are alive); SYNC and NMT frames received
  /// (from another master); the node the last foreign NMT addressed.
  { cb.node_frames() } -> std::convertible_to<std::uint64_t>;
  { cb.foreign_syncs() } -> std::convertible_to<std::uint64_t>;
  { cb.foreign_nmt() } -> std::convertible_to<std::uint64_t>;
  { cb.foreign_nmt_node() } -> std::convertible_to<std::uint8_t>;
  /// The port: bus state (may refresh the port's view) and counters.
  { b.bus_state() } -> std::same_as<hal::CanBusState>;
  { cb.port_counters() } -> std::same_as<hal::CanPortCounters>;
};

/// A bus that gives the port's two lost-frame counters alone (hal::canopen::Master).
template <class B>
concept HasLossCounters = requires(const B& b) {
  { b.loss_counters() } -> std::same_as<hal::CanLossCounters>;
};
/// The port's lost-frame counters: the bus's loss_counters() where it has one, else
/// from port_counters().
template <CycleBus Bus> [[nodiscard]] hal::CanLossCounters loss_counters(const Bus& bus) {
  if constexpr (HasLossCounters<Bus>) {
    return bus.loss_counters();
  } else {
    const hal::CanPortCounters c = bus.port_counters();
    return {c.rx_overflow, c.link_down_events};
  }
}

// ---------------------------------------------------------------- the node table
using hal::canopen::kNodes;
using hal::canopen::NodeRole;
inline constexpr std::size_t kNodeCount = hal::canopen::kNodeCount;
inline constexpr std::size_t kDriveCount = hal::canopen::kDriveCount;

/// The law is written for kJoints joints (fw/types.hpp): one drive per joint, drive i
/// (kNodes index i) moves joint i and owns arrival bit i (the joint observer's have_meas).
static_assert(kDriveCount == static_cast<std::size_t>(kJoints), "one drive per joint of the law");
constexpr bool drive_bits_are_joints() {
  for (const auto& n : kNodes) {
    if (n.role == NodeRole::kDrive && n.arrival_bit != n.index) return false;
  }
  return true;
}
static_assert(drive_bits_are_joints(), "drive i's arrival bit is bit i (JointObserver::update)");

/// The arrival bit of the node of kNodes[K] as a mask.
template <std::size_t K>
inline constexpr std::uint8_t kArrivalBit = static_cast<std::uint8_t>(1u << kNodes[K].arrival_bit);
/// The gauge's arrival bit as a mask.
inline constexpr std::uint8_t kGaugeArrivalBit = [] {
  for (const auto& n : kNodes) {
    if (n.role == NodeRole::kGauge) return static_cast<std::uint8_t>(1u << n.arrival_bit);
  }
  return std::uint8_t{0};
}();

/// The device of kNodes[K] on the bus (a drive or the gauge), chosen at compile time.
template <std::size_t K, class Bus> constexpr decltype(auto) node_device(Bus& bus) {
  if constexpr (kNodes[K].role == NodeRole::kDrive) {
    return bus.drive(kNodes[K].index);
  } else {
    return bus.gauge();
  }
}

/// f(std::integral_constant<std::size_t, K>) for every node K of the table, in table
/// order, until f returns true (a found fault); true if one did. Unrolled at compile time,
/// so each node's checks are the code of its role, with no table look-up.
template <class F> constexpr bool any_node(F&& f) {
  return [&]<std::size_t... K>(std::index_sequence<K...> /*unused*/) {
    return (f(std::integral_constant<std::size_t, K>{}) || ...);
  }
  (std::make_index_sequence<kNodeCount>{});
}

}  // namespace flexarm::fw
