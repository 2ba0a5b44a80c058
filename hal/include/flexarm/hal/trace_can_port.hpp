// A CanPort fed from a recorded bus trace (tools/trace/candump_to_trace.py), heap-free, for
// replaying a lock-step HIL run: on the host (tools/trace_replay) and on the board images.
// docs/cross.md "The trace".
//
// The trace holds the frames the controller RECEIVED, in groups keyed by when it received
// them in its own terms: (sync, tx) = SYNCs the controller had sent, frames it had sent
// since (and including) the last SYNC (before the first SYNC: all frames sent). receive()
// delivers a group once the controller's own transmissions reached its key, so a replay
// is causal: an answer is never delivered before the request it answers. In the cycle
// phase the key is (k, 1) or (k, 2): the answers to SYNC k, in cycle k.
//
// A group flagged kAfterWait (same key as the one before, but received in a later
// Master::receive() burst, after the platform waited) is delivered only after the next
// note_wait(): the replay platform calls it in wait_readable().
//
// Every frame sent is handed to a TxSink (the replay's output) and counted.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "flexarm/hal/can.hpp"

namespace flexarm::hal {

struct TraceGroup {
  std::uint32_t sync = 0;  ///< SYNCs the controller had sent
  std::uint16_t tx = 0;    ///< frames sent since (and including) that SYNC
  std::uint8_t count = 0;  ///< frames in this group (consecutive in the frame table), >= 1
  std::uint8_t flags = 0;  ///< kAfterWait: not in the same receive burst as the group before
  static constexpr std::uint8_t kAfterWait = 1;
};

/// A received frame of the trace: a classical frame, len <= 8, data bytes past len zero
/// (candump_to_trace.py writes them so; flexarm-trace-replay refuses a trace without).
struct TraceFrame {
  std::uint16_t id = 0;
  std::uint8_t len = 0;
  std::uint8_t flags = 0;  ///< 0 (classical data frame); reserved
  std::array<std::uint8_t, 8> data{};
};

/// SYNC as the master sends it (COB-ID 0x080, with or without the counter byte).
constexpr bool is_sync_frame(const CanFrame& f) { return f.id == 0x080 && f.len <= 1 && !f.rtr; }

class TxSink {
 public:
  TxSink() = default;
  TxSink(const TxSink&) = delete;
  TxSink& operator=(const TxSink&) = delete;
  TxSink(TxSink&&) = delete;
  TxSink& operator=(TxSink&&) = delete;
  virtual ~TxSink() = default;
  virtual void transmitted(const CanFrame& f) = 0;
  /// A whole batch, in order (TraceCanPort::send hands each batch over at once); a sink
  /// that keeps frames raw overrides it to take them in one call.
  virtual void transmitted_all(std::span<const CanFrame> frames) {
    for (const auto& f : frames) transmitted(f);
  }
};

/// Sink: the TxSink's type; a board names its final sink class, so that the batch goes to
/// it by a direct (inlined) call, as a CAN driver writes its transmit mailboxes.
template <class Sink = TxSink> class BasicTraceCanPort final : public CanPort {
  static_assert(std::derived_from<Sink, TxSink>);

 public:
  BasicTraceCanPort(std::span<const TraceGroup> groups, std::span<const TraceFrame> frames, Sink& sink)
      : groups_(groups), frames_(frames), sink_(sink) {}

  std::size_t send(std::span<const CanFrame> frames) override {
    // The frames since (and including) the last SYNC: counted from the batch's last SYNC,
    // or added to the count so far if the batch has none (the loop only finds SYNCs).
    const std::size_t size = frames.size();
    const CanFrame* const end = frames.data() + size;
    const CanFrame* last_sync = nullptr;
    for (const CanFrame* f = frames.data(); f != end; ++f) {
      if (is_sync_frame(*f)) {
        ++syncs_;
        last_sync = f;
      }
    }
    tx_since_sync_ = last_sync == nullptr ? tx_since_sync_ + static_cast<std::uint32_t>(size)
                                          : static_cast<std::uint32_t>(end - last_sync);
    counters_.tx_frames += size;
    sink_.transmitted_all(frames);  // one call per batch, not per frame
    return frames.size();
  }

  /// Whole groups at a time: within a group the key test of ready() cannot change (the
  /// controller sends nothing during a receive), so it is made once per group. Frames get
  /// t_ns = 0 (the lock-step platform restamps them: receive_stamped).
  /// Always inlined where the caller knows the class (fw::LoopPort<TraceCanPort>).
  [[gnu::always_inline]] std::size_t receive(std::span<RxFrame> out) override { return receive_stamped(out, 0); }

  /// receive() with every frame stamped t_ns as it is written (fw::LoopPort in lock-step:
  /// the simulated time, which does not move during a call), instead of a second pass over
  /// the frames. Nothing due (the cycle's second poll): one key test, no frame touched.
  [[gnu::always_inline]] std::size_t receive_stamped(std::span<RxFrame> out, std::uint64_t t_ns) {
    std::size_t n = 0;
    while (n < out.size() && ready()) {
      const std::size_t in_group = groups_[group_].count - in_group_;
      const std::size_t take = std::min({in_group, out.size() - n, frames_.size() - frame_});
      const TraceFrame* t = frames_.data() + frame_;
      RxFrame* r = out.data() + n;
      for (std::size_t k = 0; k < take; ++k) {
        // A classical frame: id, flags, len and the 8 data bytes (zero past len: a
        // TraceFrame's precondition); the CAN FD bytes 8..63 of out[n] are not touched
        // (len says they are not part of the frame; no decoder reads past len).
        r[k].frame.id = t[k].id;
        r[k].frame.len = t[k].len;
        r[k].frame.fd = false;
        r[k].frame.rtr = false;
        std::memcpy(r[k].frame.data.data(), t[k].data.data(), t[k].data.size());
        r[k].t_ns = t_ns;
      }
      waited_ = false;
      n += take;
      frame_ += take;
      counters_.rx_frames += take;
      in_group_ += take;
      if (in_group_ == groups_[group_].count) {
        ++group_;
        in_group_ = 0;
      }
    }
    return n;
  }

  [[nodiscard]] CanBusState bus_state() override { return CanBusState::kErrorActive; }
  [[nodiscard]] CanPortCounters counters() const override { return counters_; }
  [[nodiscard]] CanLossCounters loss_counters() const override {
    return {counters_.rx_overflow, counters_.link_down_events};
  }

  /// A frame is due: the controller has reached the next group's key.
  [[nodiscard]] bool ready() const {
    if (group_ >= groups_.size() || frame_ >= frames_.size()) return false;
    const TraceGroup& g = groups_[group_];
    const bool reached = g.sync < syncs_ || (g.sync == syncs_ && g.tx <= tx_since_sync_);
    const bool new_burst = in_group_ == 0 && (g.flags & TraceGroup::kAfterWait) != 0;
    return reached && (!new_burst || waited_);
  }
  /// The platform waited for frames (a new receive burst may come).
  void note_wait() { waited_ = true; }
  [[nodiscard]] bool exhausted() const { return group_ >= groups_.size(); }
  [[nodiscard]] std::size_t groups_delivered() const { return group_; }
  [[nodiscard]] std::uint32_t syncs_sent() const { return syncs_; }

 private:
  std::span<const TraceGroup> groups_;
  std::span<const TraceFrame> frames_;
  Sink& sink_;
  std::size_t group_ = 0;
  std::size_t in_group_ = 0;
  std::size_t frame_ = 0;
  std::uint32_t syncs_ = 0;
  std::uint32_t tx_since_sync_ = 0;
  bool waited_ = false;
  CanPortCounters counters_{};
};

/// The trace port with any TxSink (the host replay's).
using TraceCanPort = BasicTraceCanPort<TxSink>;

}  // namespace flexarm::hal
