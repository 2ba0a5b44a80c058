// flexarm-bench: Google Benchmark timings of the controller's hot paths (docs/benchmarks.md).
// No timing is asserted anywhere; CTest bench.smoke only checks that every benchmark runs.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "bench_states.hpp"
#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"

namespace fw = flexarm::fw;
namespace hal = flexarm::hal;
namespace slave = flexarm::slave;
using flexarm::bench::Region;

namespace {

// compute_model: kinematics, Jacobians, inertia/coupling terms and det A at one state.
template <class S> void BM_ComputeModel(benchmark::State& state) {
  using W = fw::Rate_rad_s<S>;
  const fw::ArmParams<S> arm{};
  fw::Vec3<fw::Angle_rad<S>> q = fw::ScenarioParams<S>{}.q0_rad;
  fw::Vec3<W> qd(W(0.3), W(-0.2), W(0.1));
  for (auto _ : state) {
    benchmark::DoNotOptimize(q.data());
    benchmark::DoNotOptimize(qd.data());
    const fw::ModelTerms<S> m = fw::compute_model(arm, q, qd);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK_TEMPLATE(BM_ComputeModel, double);
BENCHMARK_TEMPLATE(BM_ComputeModel, float);
BENCHMARK_TEMPLATE(BM_ComputeModel, fw::FixedPoint);

// control_step: one full control cycle (checks, model, entry/exit logic, reference
// acceleration, algebraic loop, eq. (12)) in the requested region, same input each time.
template <class S> void BM_ControlStep(benchmark::State& state, Region region) {
  fw::Mode mode{};
  auto in = flexarm::bench::make_step_inputs<S>(region, mode);
  if (mode != flexarm::bench::wanted_mode(region)) {
    state.SkipWithError("set-up did not reach the wanted mode");
    return;
  }
  fw::ControlOutput<S> out{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(in.meas);
    out = fw::control_step(in.arm, in.cp, in.st, in.meas, in.t_s);
    benchmark::DoNotOptimize(out);
  }
  if (out.mode != flexarm::bench::wanted_mode(region)) {
    state.SkipWithError("mode changed during the benchmark");
  }
}
// (BENCHMARK_CAPTURE cannot take a template-id: registered by name.)
const bool kControlStepRegistered = [] {
  benchmark::RegisterBenchmark("BM_ControlStep<double>/outside", BM_ControlStep<double>, Region::kOutside);
  benchmark::RegisterBenchmark("BM_ControlStep<double>/inside", BM_ControlStep<double>, Region::kInside);
  benchmark::RegisterBenchmark("BM_ControlStep<float>/outside", BM_ControlStep<float>, Region::kOutside);
  benchmark::RegisterBenchmark("BM_ControlStep<float>/inside", BM_ControlStep<float>, Region::kInside);
  benchmark::RegisterBenchmark("BM_ControlStep<fixed>/outside", BM_ControlStep<fw::FixedPoint>, Region::kOutside);
  benchmark::RegisterBenchmark("BM_ControlStep<fixed>/inside", BM_ControlStep<fw::FixedPoint>, Region::kInside);
  return true;
}();

// One cycle's PDO codec work at the master: encode the three drives' RPDO1 (target
// torque), decode the three drives' TPDO1 (feedback) and the gauge's TPDO1 (deflection).
void BM_PdoEncodeDecode(benchmark::State& state) {
  constexpr std::array<hal::pdo::NodeId, 3> kDrives{1, 2, 3};
  constexpr hal::pdo::NodeId kGauge = 4;
  std::array<hal::CanFrame, 3> feedback{};
  for (std::size_t i = 0; i < 3; ++i) {
    feedback[i] = hal::pdo::encode(kDrives[i], hal::pdo::Feedback{1000 * static_cast<std::int32_t>(i), 12, -34});
  }
  const hal::CanFrame deflection = hal::pdo::encode(kGauge, hal::pdo::Deflection{-4242});
  std::int16_t torque = 100;
  for (auto _ : state) {
    std::array<hal::CanFrame, 3> tx{};
    for (std::size_t i = 0; i < 3; ++i) tx[i] = hal::pdo::encode(kDrives[i], hal::pdo::TorqueCommand{torque});
    benchmark::DoNotOptimize(tx);
    std::array<hal::pdo::Feedback, 3> fb{};
    int ok = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      ok += hal::pdo::decode(feedback[i], kDrives[i], fb[i]) == hal::pdo::DecodeStatus::kOk ? 1 : 0;
    }
    hal::pdo::Deflection d{};
    ok += hal::pdo::decode(deflection, kGauge, d) == hal::pdo::DecodeStatus::kOk ? 1 : 0;
    benchmark::DoNotOptimize(fb);
    benchmark::DoNotOptimize(d);
    benchmark::DoNotOptimize(ok);
    torque = static_cast<std::int16_t>(-torque);
  }
  // Sanity outside the timed loop: every decode must succeed.
  std::array<hal::pdo::Feedback, 3> fb{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (hal::pdo::decode(feedback[i], kDrives[i], fb[i]) != hal::pdo::DecodeStatus::kOk) {
      state.SkipWithError("PDO decode failed");
    }
  }
}
BENCHMARK(BM_PdoEncodeDecode);

// The drive's SDO server answering one expedited request: upload of 0x6076 (rated
// torque) or download of 0x1017 (heartbeat time, the same value every time), including
// decode, object-dictionary lookup/limit checks and the response encode.
void BM_SdoServer(benchmark::State& state, bool download) {
  constexpr hal::canopen::NodeId kNode = 2;
  slave::od::Dictionary dict{slave::od::drive_entries(), kNode};
  slave::SdoServer server{dict};
  hal::sdo::Message req{};
  if (download) {
    req = {hal::sdo::Kind::kDownloadRequest, 0x1017, 0, 2, 100};
  } else {
    req = {hal::sdo::Kind::kUploadRequest, 0x6076, 0, 0, 0};
  }
  const hal::CanFrame rx = hal::sdo::encode(kNode, true, req);
  const hal::sdo::Kind want = download ? hal::sdo::Kind::kDownloadResponse : hal::sdo::Kind::kUploadResponse;
  hal::sdo::Message resp{};
  const auto first = server.handle(rx);
  if (!first || hal::sdo::decode(*first, kNode, false, resp) != hal::canopen::DecodeStatus::kOk || resp.kind != want) {
    state.SkipWithError("SDO server did not answer the request as expected");
    return;
  }
  for (auto _ : state) {
    auto r = server.handle(rx);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK_CAPTURE(BM_SdoServer, upload, false);
BENCHMARK_CAPTURE(BM_SdoServer, download, true);

}  // namespace

BENCHMARK_MAIN();
