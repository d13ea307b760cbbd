#include "engine/connection_batch.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "engine/connection_kernel.h"
#include "engine/exp.h"
#include "engine/step_loops.h"

namespace haulsim {

namespace {

void Append(ConnectionBatch::Side& b, const SideConstants& k) {
  b.slack_m.push_back(k.slack_m);
  b.engagement_m.push_back(k.engagement_m);
  b.travel_m.push_back(k.travel_m);
  b.preload_N.push_back(k.preload_N);
  b.ramp_slope_N_per_m.push_back(k.ramp_slope_N_per_m);
  b.span_N.push_back(k.span_N);
  b.spring_travel_m.push_back(k.spring_travel_m);
  b.spring_exponent.push_back(k.spring_exponent);
  b.spring_full_N.push_back(k.spring_force_full_N);
  b.limiting_stiffness_N_per_m.push_back(k.limiting_stiffness_N_per_m);
  b.tan_wedge_angle.push_back(k.tan_wedge_angle);
  b.mu_kinetic.push_back(k.mu_kinetic);
  b.mu_drop.push_back(k.mu_drop);
  b.stribeck_velocity_mps.push_back(k.stribeck_velocity_mps);
  b.quadratic.push_back(k.exponent_kind == 2 ? 1.0 : 0.0);
  b.engagement_bound_N_per_m.push_back(k.engagement_bound_N_per_m);
}

}  // namespace

ConnectionBatch DeriveConnectionBatch(const std::vector<ConnectionConstants>& c) {
  ConnectionBatch b;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const ConnectionConstants& k = c[i];
    Append(b.draft, k.draft);
    Append(b.buff, k.buff);
    const bool improved = k.smoothing == Smoothing::kImproved;
    b.weight_offset.push_back(improved ? 1.0 : 0.0);
    b.weight_scale.push_back(improved ? 2.0 : 1.0);
    b.band_top_mps.push_back(improved ? 0.0 : k.smoothing_velocity_mps);
    b.v0_mps.push_back(k.smoothing_velocity_mps);
    b.weight_slope_per_mps.push_back(b.weight_scale.back() / k.smoothing_velocity_mps);  // Weight's slope
    const bool cubic = k.smoothing_shape == SmoothingShape::kCubic;
    b.cubic.push_back(cubic ? 1.0 : 0.0);
    b.any_cubic = b.any_cubic || cubic;
    b.table.push_back(k.model == DraftGearModel::kLookupTable ? 1.0 : 0.0);
    const bool exact = k.draft.exponent_kind != 0 && k.buff.exponent_kind != 0;
    if (k.model != DraftGearModel::kWedgeSpring || !exact) b.scalar.push_back(i);
  }
  return b;
}

namespace {

bool HasAvx2() {
#if defined(HAULSIM_AVX2_KERNEL)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

kernel::SidePointers Pointers(const ConnectionBatch::Side& x) {
  return {x.slack_m.data(),         x.engagement_m.data(),  x.travel_m.data(),
          x.preload_N.data(),       x.ramp_slope_N_per_m.data(), x.span_N.data(),
          x.spring_travel_m.data(), x.spring_exponent.data(), x.spring_full_N.data(),
          x.limiting_stiffness_N_per_m.data(), x.tan_wedge_angle.data(), x.mu_kinetic.data(),
          x.mu_drop.data(),         x.stribeck_velocity_mps.data(), x.quadratic.data(),
          x.engagement_bound_N_per_m.data()};
}

}  // namespace

kernel::BatchPointers KernelPointers(const ConnectionBatch& b) {
  return {Pointers(b.draft),      Pointers(b.buff),  b.weight_offset.data(), b.weight_scale.data(),
          b.band_top_mps.data(), b.v0_mps.data(), b.weight_slope_per_mps.data(), b.table.data(),
          b.cubic.data(),        b.any_cubic};
}

namespace {
std::atomic<bool> g_scalar_only{false};
}  // namespace

bool ConnectionKernelVectorised() {
  static const bool avx2 = HasAvx2();
  return avx2 && !g_scalar_only.load(std::memory_order_relaxed);
}

void UseScalarConnectionKernels(bool scalar_only) { g_scalar_only.store(scalar_only, std::memory_order_relaxed); }

namespace kernel {
const LoopTable kBaselineLoops = {&step_loops::AtRest,   &step_loops::Differences,
                                  &step_loops::Stage1,   &step_loops::Stage2Rx,  &step_loops::ChainRhs,
                                  &step_loops::Errors,   &step_loops::FilterRhs, &step_loops::Update,   &step_loops::Turns,     &step_loops::Envelopes,
                                  &step_loops::AccelerationEnvelopes};
}  // namespace kernel

const kernel::LoopTable& Loops() {
#if defined(HAULSIM_AVX2_KERNEL)
  if (ConnectionKernelVectorised()) return kernel::kAvx2Loops;
#endif
  return kernel::kBaselineLoops;
}

void EvaluateConnectionBatch(const ConnectionBatch& b, const ConnectionConstants* c, const DraftGearParams* p,
                             const double* delta, const double* delta_dot, double* ex, double* F, double* dF_ddelta,
                             double* dF_dvelocity, ConnectionKernel kernel) {
  const std::size_t n = b.size();
  const bool both = dF_ddelta && dF_dvelocity;
  // Fewer than four connections (the impact tests of a calibration): no group for the
  // pass, and one by one costs less than setting it up. Most of them outside the pass
  // (a fitted spring exponent, look-up tables): the pass would be done for nothing.
  if (kernel == ConnectionKernel::kScalar || n < 4 || 2 * b.scalar.size() > n || !ConnectionKernelVectorised() ||
      (!both && (dF_ddelta || dF_dvelocity))) {
    EvaluateConnections(c, p, n, delta, delta_dot, F, dF_ddelta, dF_dvelocity);
    return;
  }
  // exp(-|v| / v_s) of Friction(), on the side each connection loads, where it is
  // out of its slack (the pass masks the others): exponents and exp four at a time
  // where exp is (ExpVectorised), else the exponents four at a time and exp on the
  // connections out of their slack only, a chunk at a time. Only for the connections
  // the pass takes, [0, n - n % 4): the rest go one by one below.
  std::size_t done = 0;
#if defined(HAULSIM_AVX2_KERNEL)
  const kernel::BatchPointers bp = KernelPointers(b);
  const std::size_t n_pass = n - n % 4;
  if (ExpVectorised()) {
    kernel::StribeckExpAvx2(bp, 0, n_pass, delta, delta_dot, GlibcExpTable(), ex);
  } else {
    constexpr std::size_t kChunk = 256;  // a multiple of 4
    unsigned engaged[kChunk];
    for (std::size_t begin = 0; begin < n_pass; begin += kChunk) {
      std::size_t m = 0;
      kernel::StribeckArgumentsAvx2(bp, begin, std::min(n_pass, begin + kChunk), delta, delta_dot, ex, engaged, &m);
      for (std::size_t k = 0; k < m; ++k) ex[engaged[k]] = Exp(ex[engaged[k]]);
    }
  }
  done = kernel::PassAvx2(bp, n, delta, delta_dot, ex, F, dF_ddelta, dF_dvelocity);
#endif
  auto one_by_one = [&](std::size_t i) {
    const ConnectionForce f = EvaluateConnection(c[i], p[i], delta[i], delta_dot[i]);
    F[i] = f.F_N;
    if (both) {
      dF_ddelta[i] = f.dF_ddelta;
      dF_dvelocity[i] = f.dF_dvelocity;
    }
  };
  for (std::size_t i = done; i < n; ++i) one_by_one(i);  // the last n % 4
  for (const std::size_t i : b.scalar)
    if (i < done) one_by_one(i);  // those of the last n % 4 are done
}

}  // namespace haulsim
