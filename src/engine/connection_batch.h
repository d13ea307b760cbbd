// Every connection of a train evaluated at once, Eq. (1) of [Wu2014], in a form that
// runs four connections per instruction: a structure of arrays (one array per
// constant and side) and one branch-free pass (connection_kernel_avx2.cc) that takes
// both sides, every region of the characteristic and both smoothing approaches as
// selects. On processors without AVX2 the connections are evaluated one by one: with
// SSE2's two lanes and no blend instruction the pass costs more than the branches it
// saves. It gives the same forces and derivatives, to
// the bit, as EvaluateConnection (draft_gear.h) one connection at a time: the same
// operations in the same order, only chosen by masks instead of branches
// (tests/engine/connection_batch_test.cc).
//
// The wedge-spring model with spring exponents 1 and 2 (r^(n-1) without pow) goes
// through the pass. Connections it cannot take (look-up tables, other exponents) are
// listed in `scalar` and evaluated one by one after it.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/draft_gear.h"

namespace haulsim {

struct ConnectionBatch {
  // One side (draft or buff) of every connection; entry i is connection i.
  struct Side {
    std::vector<double> slack_m, engagement_m, travel_m, preload_N, ramp_slope_N_per_m, span_N, spring_travel_m,
        spring_exponent, spring_full_N, limiting_stiffness_N_per_m, tan_wedge_angle, mu_kinetic, mu_drop,
        stribeck_velocity_mps;
    std::vector<double> quadratic;  // 1 where the spring exponent is 2 (r^(n-1) = r), 0 where it is 1
    std::vector<double> engagement_bound_N_per_m;  // for the step's error control
  };
  Side draft, buff;
  // Branch weight of Fig. 4: w = clamp(offset + (scale q) / v0, -1, 1), with slope
  // scale / v0 for -v0 < q < band_top. Improved smoothing: offset 1, scale 2,
  // band_top 0; traditional: offset 0, scale 1, band_top v0.
  std::vector<double> weight_offset, weight_scale, band_top_mps, v0_mps;
  std::vector<double> weight_slope_per_mps;  // scale / v0, divided once here
  // The cubic shape (SmoothingShape::kCubic): 1 where the connection has it;
  // any_cubic when one connection has it. (The band's width is band_top + v0.)
  std::vector<double> cubic;
  bool any_cubic = false;
  std::vector<double> table;        // 1 for a look-up-table gear (its regions differ)
  std::vector<std::size_t> scalar;  // connections evaluated one by one
  std::size_t size() const { return v0_mps.size(); }
};

ConnectionBatch DeriveConnectionBatch(const std::vector<ConnectionConstants>& c);

enum class ConnectionKernel {
  kBest,    // the AVX2 pass where the processor has it, else one by one
  kScalar,  // one by one (EvaluateConnections of draft_gear.h)
};

// F (N) and, when dF_ddelta / dF_dvelocity are not null, the partial derivatives
// (unclamped) of every connection; c and p are the per-connection constants and
// records the batch was derived from (the connections in b.scalar read them).
// ex is scratch of b.size() entries. Both kernels give the same numbers to the bit.
void EvaluateConnectionBatch(const ConnectionBatch& b, const ConnectionConstants* c, const DraftGearParams* p,
                             const double* delta_m, const double* delta_dot_mps, double* ex, double* F_N,
                             double* dF_ddelta, double* dF_dvelocity,
                             ConnectionKernel kernel = ConnectionKernel::kBest);

// True when ConnectionKernel::kBest, and the step's error estimate, run the
// vectorised kernels on this processor (an x86-64 build on a processor with AVX2).
bool ConnectionKernelVectorised();
// Process-wide: evaluate one connection at a time everywhere, as on a processor
// without AVX2 (for tests and side-by-side timings; the numbers are the same).
void UseScalarConnectionKernels(bool scalar_only);

namespace kernel {
struct BatchPointers;
struct LoopTable;
}
// The element-wise loops of the step and the peak search (step_loops.h) for this
// processor: the AVX2 build where ConnectionKernelVectorised(), else the baseline.
const kernel::LoopTable& Loops();
// The batch's arrays as the vectorised kernels take them (connection_kernel.h).
kernel::BatchPointers KernelPointers(const ConnectionBatch& b);

}  // namespace haulsim
