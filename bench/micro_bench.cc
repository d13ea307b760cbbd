// Google Benchmark micro-benchmarks of the engine's hot paths and of the sweep's
// per-run model build: one connection evaluation (Eq. (1)), one right-hand side and
// one solver step of the 112-vehicle TDEAS case-study train, one BuildRunModel.
// Usage: micro_bench [--benchmark_repetitions=3 --benchmark_report_aggregates_only=true]
// The RHS and step benchmarks also report ns_per_vehicle (items = vehicles).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/draft_gear.h"
#include "engine/simulation.h"
#include "io/scenario.h"
#include "io/study.h"
#include "sweep/sweep.h"

namespace {

const std::string kCaseScenario = HAULSIM_SOURCE_DIR "/studies/tdeas_case/trip.toml";

// The case-study model, read once.
const haulsim::TrainModel& CaseModel() {
  static const haulsim::TrainModel m = haulsim::io::LoadScenario(kCaseScenario).model;
  return m;
}

// A running state of the case-study train: 60 km/h, every connection stretched
// 20 mm past its draft slack (in the spring range), traction handle at 0.5.
haulsim::TrainState RunningState(const haulsim::TrainModel& m) {
  haulsim::TrainState s = haulsim::InitialState(m);
  const double v = 60.0 / 3.6;
  std::fill(s.v.begin(), s.v.end(), v);
  for (std::size_t i = 0; i + 1 < m.n_vehicles(); ++i) {
    const double delta = m.connections[i].draft.slack_m + 0.020;
    s.x[i + 1] = s.x[i] - m.spacing_m[i] - delta;
  }
  s.controls.traction = 0.5;
  return s;
}

// Counter of seconds per vehicle (shown as ns) from the iteration count.
benchmark::Counter PerVehicle(std::size_t n) {
  return benchmark::Counter(static_cast<double>(n),
                            benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Measures one EvaluateConnection of the library's MT2 gear, cycling over eight
// states (slack, engagement, draft/buff loading and unloading, smoothing band, solid).
void BM_ConnectionEvaluation(benchmark::State& state) {
  const haulsim::TrainModel& m = CaseModel();
  const auto it = std::find(m.gear_names.begin(), m.gear_names.end(), "MT2");
  if (it == m.gear_names.end()) throw std::runtime_error("no MT2 gear in the library");
  haulsim::DraftGearParams g = m.gears[static_cast<std::size_t>(it - m.gear_names.begin())];
  haulsim::SplitSlack(g);  // side slack 4.9 mm; spring range 6.9 .. 170.9 mm
  struct Point {
    double delta_m, rate_mps;
  };
  static constexpr std::array<Point, 8> kPoints{{
      {0.002, 0.05},     // inside the slack
      {0.0058, 0.01},    // engaging (preload ramp), loading
      {0.050, 0.02},     // draft spring range, loading
      {0.060, -0.02},    // draft spring range, unloading
      {0.080, -0.005},   // draft, inside the smoothing band
      {-0.060, -0.03},   // buff spring range, loading
      {-0.040, 0.01},    // buff spring range, unloading
      {0.175, 0.01},     // solid (limiting stiffness)
  }};
  std::size_t k = 0;
  for (auto _ : state) {
    const Point& p = kPoints[k++ & 7u];
    haulsim::ConnectionForce f = haulsim::EvaluateConnection(g, p.delta_m, p.rate_mps);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ConnectionEvaluation);

// Measures one full right-hand side (every force, with the Jacobian) of the 112-vehicle train.
void BM_RightHandSide112(benchmark::State& state) {
  const haulsim::TrainModel& m = CaseModel();
  const haulsim::TrainState s = RunningState(m);
  haulsim::Workspace ws(m);
  for (auto _ : state) {
    haulsim::EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
    benchmark::DoNotOptimize(ws.accel_mps2.data());
    benchmark::ClobberMemory();
  }
  const std::size_t n = m.n_vehicles();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.counters["ns_per_vehicle"] = PerVehicle(n);
}
BENCHMARK(BM_RightHandSide112);

// Measures one solver step (the model's scheme: the default, rosenbrock2_midpoint, since item 15 of
// docs/performance.md; rosenbrock2 before) of the 112-vehicle train at h = 5 ms.
// Each iteration includes: the EvaluateForces with Jacobian at the current state that Step's
// contract requires, then Step itself (its stage evaluations and chain solves); every 256
// iterations also the copy back to the running state (amortized, so the state stays near it).
// Every step is taken at h (no rejection): the uniform stretch starts a transient whose error
// estimate exceeds 1, which does not change the cost of a step.
void BM_Step112(benchmark::State& state) {
  const haulsim::TrainModel& m = CaseModel();
  const haulsim::TrainState s0 = RunningState(m);
  haulsim::TrainState s = s0;
  haulsim::Workspace ws(m);
  const double h = 0.005;
  std::size_t k = 0;
  for (auto _ : state) {
    if ((++k & 255u) == 0) s = s0;  // same sizes: no allocation
    haulsim::EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
    const double err = haulsim::Step(m, s, ws, h);
    benchmark::DoNotOptimize(err);
    benchmark::ClobberMemory();
  }
  const std::size_t n = m.n_vehicles();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.counters["ns_per_vehicle"] = PerVehicle(n);
}
BENCHMARK(BM_Step112);

// Measures the linear algebra of one rosenbrock2 try of the 112-vehicle train at h = 5 ms:
// the tridiagonal factorisation (chain::Factor) and its two solves (chain::Solve), with the
// Jacobian of the running state.
void BM_ChainSolve112(benchmark::State& state) {
  const haulsim::TrainModel& m = CaseModel();
  const haulsim::TrainState s = RunningState(m);
  haulsim::Workspace ws(m);
  haulsim::EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
  const std::size_t n = m.n_vehicles();
  const double gh = (1.0 + 1.0 / std::sqrt(2.0)) * 0.005;
  std::vector<double> r(n), x(n);
  for (auto _ : state) {
    haulsim::chain::Factor(n, m.inertia_kg.data(), ws.C_Ns_per_m.data(), ws.K_N_per_m.data(), s.stuck.data(), gh,
                           ws.tri);
    for (int stage = 0; stage < 2; ++stage) {
      std::copy(ws.force_N.begin(), ws.force_N.end(), r.begin());
      haulsim::chain::Solve(n, ws.tri, r.data(), x.data());
      benchmark::DoNotOptimize(x.data());
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.counters["ns_per_vehicle"] = PerVehicle(n);
}
BENCHMARK(BM_ChainSolve112);

void ModelBuild(benchmark::State& state, const std::string& study) {
  const haulsim::sweep::RunPlan plan = haulsim::sweep::MakePlan(haulsim::io::LoadStudy(study));
  std::size_t k = 0;
  for (auto _ : state) {
    haulsim::TrainModel m = haulsim::sweep::BuildRunModel(plan, k);
    benchmark::DoNotOptimize(m.mass_kg.data());
    if (++k == plan.rows) k = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

// Measures one BuildRunModel of the two-wagon impact study (bench/studies/impact_build.toml), cycling over its runs.
void BM_ModelBuild(benchmark::State& state) {
  ModelBuild(state, HAULSIM_SOURCE_DIR "/bench/studies/impact_build.toml");
}
BENCHMARK(BM_ModelBuild)->Unit(benchmark::kMicrosecond);

// Measures one BuildRunModel of the 112-vehicle study (bench/studies/case_build.toml), cycling over its runs.
void BM_ModelBuild112(benchmark::State& state) {
  ModelBuild(state, HAULSIM_SOURCE_DIR "/bench/studies/case_build.toml");
}
BENCHMARK(BM_ModelBuild112)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
