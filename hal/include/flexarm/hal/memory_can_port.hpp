// In-memory CanPort for unit tests and lock-step simulation: two fixed-capacity rings
// (tx: what the owner sent; rx: what the "bus" delivers to the owner). Heap-free.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/clock.hpp"

namespace flexarm::hal {

/// Fixed-capacity FIFO ring of T.
template <class T, std::size_t N> class Ring {
 public:
  bool push(const T& v) {
    if (size_ == N) return false;
    buf_[(head_ + size_) % N] = v;
    ++size_;
    return true;
  }
  std::optional<T> pop() {
    if (size_ == 0) return std::nullopt;
    T v = buf_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return v;
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  void clear() { head_ = size_ = 0; }

 private:
  std::array<T, N> buf_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

/// The test side injects frames with inject() (stamped with the clock) and takes what the
/// owner sent with take_tx(). Frames with a bad id/len are accepted on send (a bus would
/// carry them) but counted in tx_dropped if the ring is full or the port is down.
template <std::size_t N = 256> class MemoryCanPort final : public CanPort {
 public:
  explicit MemoryCanPort(const Clock& clock) : clock_(clock) {}

  std::size_t send(std::span<const CanFrame> frames) override {
    std::size_t n = 0;
    for (const auto& f : frames) {
      if (state_ == CanBusState::kBusOff || state_ == CanBusState::kInterfaceDown || !tx_.push(f)) {
        ++counters_.tx_dropped;
        continue;
      }
      ++counters_.tx_frames;
      ++n;
    }
    return n;
  }
  std::size_t receive(std::span<RxFrame> out) override {
    std::size_t n = 0;
    while (n < out.size()) {
      auto f = rx_.pop();
      if (!f) break;
      out[n++] = *f;
      ++counters_.rx_frames;
    }
    return n;
  }
  [[nodiscard]] CanBusState bus_state() override { return state_; }
  [[nodiscard]] CanPortCounters counters() const override { return counters_; }

  // ---- test side
  bool inject(const CanFrame& f) { return inject_at(f, clock_.now_ns()); }
  bool inject_at(const CanFrame& f, std::uint64_t t_ns) {
    const bool ok = rx_.push(RxFrame{f, t_ns});
    if (!ok) ++counters_.rx_overflow;  // as a socket's full receive queue
    return ok;
  }
  std::optional<CanFrame> take_tx() { return tx_.pop(); }
  [[nodiscard]] std::size_t tx_pending() const { return tx_.size(); }
  void set_bus_state(CanBusState s) {
    if (s == CanBusState::kInterfaceDown && state_ != s) ++counters_.link_down_events;
    state_ = s;
  }

 private:
  const Clock& clock_;
  Ring<CanFrame, N> tx_{};
  Ring<RxFrame, N> rx_{};
  CanBusState state_ = CanBusState::kErrorActive;
  CanPortCounters counters_{};
};

}  // namespace flexarm::hal
