// A CanPort that collects the frames the emulated nodes send during one on_frames()/poll()
// and hands them to the real port in one send() (one sendmmsg on SocketCAN).
// Inline on purpose (hal is -fno-rtti; see canopen_master.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "flexarm/hal/can.hpp"

namespace flexarm::plant::nodes {

class TxBatch final : public hal::CanPort {
 public:
  static constexpr std::size_t kCapacity = 64;
  explicit TxBatch(hal::CanPort& out) : out_(out) {}

  std::size_t send(std::span<const hal::CanFrame> frames) override {
    for (const auto& f : frames) {
      if (n_ == kCapacity) flush();
      buf_[n_++] = f;
    }
    return frames.size();
  }
  std::size_t receive(std::span<hal::RxFrame> out) override { return out_.receive(out); }
  [[nodiscard]] hal::CanBusState bus_state() override { return out_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return out_.counters(); }

  /// Sends what was collected; returns how many the port accepted.
  std::size_t flush() {
    const std::size_t n = n_;
    n_ = 0;
    if (n == 0) return 0;
    const std::size_t ok = out_.send(std::span<const hal::CanFrame>(buf_.data(), n));
    sent_ += ok;
    dropped_ += n - ok;
    return ok;
  }
  [[nodiscard]] std::size_t pending() const { return n_; }
  [[nodiscard]] std::uint64_t sent() const { return sent_; }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  [[nodiscard]] hal::CanPort& port() { return out_; }

 private:
  hal::CanPort& out_;
  std::array<hal::CanFrame, kCapacity> buf_{};
  std::size_t n_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace flexarm::plant::nodes
