// The element-wise loops of the rosenbrock2 step (StepRos2 in integrator.cc) and of the
// trip's peak search (TripLoop::SearchPeaks in simulation.cc), written once and
// compiled twice: in connection_batch.cc for the x86-64 baseline, and in
// connection_kernel_avx2.cc for AVX2. Each file makes a table of them
// (kernel::LoopTable, connection_kernel.h), and Loops() picks one at run time. They
// have internal linkage in each file, so neither copy can stand in for the other, and
// this header includes nothing with inline functions. Plain IEEE arithmetic on
// restrict-qualified arrays, which the compiler vectorises: the same numbers either
// way (tests/engine/connection_batch_test.cc runs a trip both ways).
#pragma once

#include <cstddef>

namespace haulsim::step_loops {
namespace {

// The connections' deflections and rates, the first loop of EvaluateForces
// (simulation.cc): delta_i = x_i - x_{i+1} - spacing_i, rate_i = v_i - v_{i+1}.
inline void Differences(std::size_t nc, const double* __restrict x, const double* __restrict v,
                        const double* __restrict spacing, double* __restrict delta, double* __restrict rate) {
  for (std::size_t i = 0; i < nc; ++i) {
    delta[i] = x[i] - x[i + 1] - spacing[i];
    rate[i] = v[i] - v[i + 1];
  }
}

// How many vehicles are at rest by UpdateStick's test (simulation.cc): the velocity is
// zero, crossed zero since v_prev, or is inside the rest band.
inline std::size_t AtRest(std::size_t n, const double* __restrict v, const double* __restrict v_prev, double rest) {
  long long count = 0;  // a count rather than a flag, so that the loop vectorises
  for (std::size_t i = 0; i < n; ++i)
    count += ((v[i] == 0.0) | (v_prev[i] * v[i] < 0.0) | (__builtin_fabs(v[i]) < rest)) ? 1 : 0;
  return static_cast<std::size_t>(count);
}

// Stage 1's end point: k1x = v + g h k1v, x1 = x + h k1x, v1 = v + h k1v.
inline void Stage1(std::size_t n, double gh, double h, const double* __restrict x, const double* __restrict v,
                   const double* __restrict k1v, double* __restrict k1x, double* __restrict x1,
                   double* __restrict v1) {
  for (std::size_t i = 0; i < n; ++i) {
    k1x[i] = v[i] + gh * k1v[i];
    x1[i] = x[i] + h * k1x[i];
    v1[i] = v[i] + h * k1v[i];
  }
}

// Stage 2's position part of the right-hand side: k2x = v1 - a k1x (a = 2 for
// rosenbrock2, 1 for rosenbrock2_midpoint; integrator.cc).
inline void Stage2Rx(std::size_t n, double a, const double* __restrict v1, const double* __restrict k1x,
                     double* __restrict k2x) {
  for (std::size_t i = 0; i < n; ++i) k2x[i] = v1[i] - a * k1x[i];
}

// Adds the coupler terms g h (K rx) of the linear system's right-hand side to r: the
// terms f_j = g h K_j (rx_j - rx_{j+1}) pull vehicle j back and j + 1 on. A walk
// along the train adds each vehicle's front term (+f_{j-1}) before its rear one
// (-f_j); element-wise, in that order, the sums are the walk's to the bit. f is
// scratch of n - 1.
inline void AddCouplerTerms(std::size_t n, double gh, const double* __restrict K, const double* __restrict rx,
                            double* __restrict f, double* __restrict r) {
  if (n < 2) return;
  for (std::size_t j = 0; j + 1 < n; ++j) f[j] = gh * K[j] * (rx[j] - rx[j + 1]);
  r[0] -= f[0];
  for (std::size_t i = 1; i + 1 < n; ++i) r[i] = r[i] + f[i - 1] - f[i];
  r[n - 1] += f[n - 2];
}

// The linear system's right-hand side: r = F - a M k1v (stage 2; F - 0.0 for stage 1,
// k1v null) + g h (K rx).
inline void ChainRhs(std::size_t n, double gh, double a, const double* __restrict F, const double* __restrict M,
                     const double* __restrict K, const double* __restrict rx, const double* __restrict k1v,
                     double* __restrict f, double* __restrict r) {
  if (k1v) {
    for (std::size_t i = 0; i < n; ++i) r[i] = F[i] - a * M[i] * k1v[i];
  } else {
    for (std::size_t i = 0; i < n; ++i) r[i] = F[i] - 0.0;  // as F - (stage 2 term 0)
  }
  AddCouplerTerms(n, gh, K, rx, f, r);
}

// The local error against the embedded first-order solution y_n + h k1, after stage
// 2's position part is completed (k2x += g h k2v): e = (c h) (w k1 + k2), with
// (c, w) = (1/2, 1) for rosenbrock2 and (1, 0) for rosenbrock2_midpoint.
inline void Errors(std::size_t n, double h, double gh, double c, double w, const double* __restrict k1x,
                   const double* __restrict k1v, double* __restrict k2x, const double* __restrict k2v,
                   double* __restrict ex, double* __restrict ev) {
  for (std::size_t i = 0; i < n; ++i) {
    k2x[i] += gh * k2v[i];
    ev[i] = c * h * (w * k1v[i] + k2v[i]);
    ex[i] = c * h * (w * k1x[i] + k2x[i]);
  }
}

// The right-hand side of the filtered error estimate W^-1 e (ErrorEstimate::kFiltered
// of train_model.h): r = M ev + g h (K ex), ChainRhs with F = M ev. f is scratch of
// n - 1.
inline void FilterRhs(std::size_t n, double gh, const double* __restrict M, const double* __restrict K,
                      const double* __restrict ex, const double* __restrict ev, double* __restrict f,
                      double* __restrict r) {
  for (std::size_t i = 0; i < n; ++i) r[i] = M[i] * ev[i];
  AddCouplerTerms(n, gh, K, ex, f, r);
}

// The new state. With the filtered estimate (gh_filter = g h), ev holds the velocity
// part of W^-1 e (the solve of FilterRhs), and ex += g h ev completes its position
// part; with the plain one (gh_filter = 0), ex and ev are e as Errors left it. Each
// velocity's error over its tolerance (against the velocity at the step's start:
// tol_v + rel |v|, with tol_near in place of tol_v for a vehicle slower than v_near),
// the start positions kept, y += h (b1 k1 + b2 k2). Returns the largest ratio.
inline double Update(std::size_t n, double h, double b1, double b2, double gh_filter, double tol_v, double rel,
                     double v_near, double tol_near, const double* __restrict k1x, const double* __restrict k1v,
                     const double* __restrict k2x, const double* __restrict k2v, double* __restrict ex,
                     const double* __restrict ev, double* __restrict ratio, double* __restrict x_start,
                     double* __restrict x, double* __restrict v) {
  if (gh_filter != 0.0)
    for (std::size_t i = 0; i < n; ++i) ex[i] += gh_filter * ev[i];
  for (std::size_t i = 0; i < n; ++i) {
    const double speed = __builtin_fabs(v[i]);
    ratio[i] = __builtin_fabs(ev[i]) / ((speed < v_near ? tol_near : tol_v) + rel * speed);
    x_start[i] = x[i];
    x[i] += h * (b1 * k1x[i] + b2 * k2x[i]);
    v[i] += h * (b1 * k1v[i] + b2 * k2v[i]);
  }
  double err_v = 0.0;
  for (std::size_t i = 0; i < n; ++i) err_v = err_v < ratio[i] ? ratio[i] : err_v;  // std::max(err_v, ratio[i])
  return err_v;
}

// The peak search: flags[i] = 1 where connection i turned round within the step (its
// rate at the start, v_prev[i] - v_prev[i + 1], and at the end, rate[i], of opposite
// signs), else 0.
inline void Turns(std::size_t nc, const double* __restrict v_prev, const double* __restrict rate,
                  double* __restrict flags) {
  for (std::size_t i = 0; i < nc; ++i) flags[i] = (v_prev[i] - v_prev[i + 1]) * rate[i] < 0.0 ? 1.0 : 0.0;
}

// The peak search at the step point: each connection's force and deflection
// envelopes (std::max and std::min lane by lane), the force kept for the next step,
// and the step's largest and smallest force (*hi, *lo).
inline void Envelopes(std::size_t nc, const double* __restrict force, const double* __restrict defl,
                      double* __restrict f_hi, double* __restrict f_lo, double* __restrict d_hi,
                      double* __restrict d_lo, double* __restrict f_prev, double* hi, double* lo) {
  for (std::size_t i = 0; i < nc; ++i) {
    f_hi[i] = f_hi[i] < force[i] ? force[i] : f_hi[i];
    f_lo[i] = force[i] < f_lo[i] ? force[i] : f_lo[i];
    d_hi[i] = d_hi[i] < defl[i] ? defl[i] : d_hi[i];
    d_lo[i] = defl[i] < d_lo[i] ? defl[i] : d_lo[i];
    f_prev[i] = force[i];
  }
  double h = -__builtin_inf(), l = __builtin_inf();
  for (std::size_t i = 0; i < nc; ++i) {
    h = h < force[i] ? force[i] : h;
    l = force[i] < l ? force[i] : l;
  }
  *hi = h;
  *lo = l;
}

// Each vehicle's acceleration envelope: a_env = max(a_env, |accel|).
inline void AccelerationEnvelopes(std::size_t n, const double* __restrict accel, double* __restrict a_env) {
  for (std::size_t i = 0; i < n; ++i) {
    const double a = __builtin_fabs(accel[i]);
    a_env[i] = a_env[i] < a ? a : a_env[i];
  }
}

}  // namespace
}  // namespace haulsim::step_loops
