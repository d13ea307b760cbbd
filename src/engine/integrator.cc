// Time integration of the train (docs/integration.md; measurements in
// docs/integration.md). The state is y = (x, v); the energy work integrals of Eq. (7)
// are integrated alongside with the same scheme.
//
//  * rosenbrock2 (default): the two-stage, L-stable, second-order Rosenbrock method
//    ROS2 of Verwer, Spee, Blom and Hundsdorfer (SIAM J. Sci. Comput. 20, 1999):
//        W k1 = f(y_n),  W k2 = f(y_n + h k1) - 2 k1,  y_{n+1} = y_n + h (3/2 k1 + 1/2 k2)
//    with W = I - gamma h J, gamma = 1 + 1/sqrt(2). J holds the coupler stiffness and
//    damping (the stiff part); ROS2 keeps order 2 for any J (a W-method), so the
//    resistance and traction terms are left out of J. Because the train is a chain,
//    W reduces to one symmetric tridiagonal solve per stage: O(n) per step.
//  * rk4: classical explicit Runge-Kutta.
//  * symplectic_euler: v += h a(x, v), x += h v; the common explicit baseline.
#include <algorithm>
#include <cmath>

#include "engine/connection_kernel.h"
#include "engine/simulation.h"

namespace haulsim {
namespace {

void Accumulate(WorkIntegrals& w, const PowerTerms& p, double f) {
  w.traction += f * p.traction;
  w.dynamic_brake += f * p.dynamic_brake;
  w.propulsion += f * p.propulsion;
  w.curving += f * p.curving;
  w.air_brake += f * p.air_brake;
  w.gear += f * p.gear;
  w.gear_loading += f * p.gear_loading;
  w.gear_unloading += f * (p.gear - p.gear_loading);
}

// Factors W' = M - g h C - g^2 h^2 K (tridiagonal, symmetric, diagonally dominant:
// M > 0 and the connection terms e >= 0) once per step. Row i reads
//   a_i kv_{i-1} + b_i kv_i + c_i kv_{i+1} = r_i,  a_i = -e_{i-1}, c_i = -e_i,
//   b_i = M_i + e_{i-1} + e_i.
// The elimination runs from both ends at once and meets in the middle row ("burn at
// both ends"): two independent recurrences, so the division of one row overlaps
// with the other's instead of each row waiting for the one before. Rows above the
// middle eliminate a_i (Thomas): tri_b holds 1/pivot, tri_a a_i/pivot, tri_cp
// c_i/pivot; rows below eliminate c_i: tri_b holds 1/pivot, tri_a c_i/pivot and
// tri_cp a_i/pivot; the middle row holds 1/pivot, a_m and c_m. Rows of vehicles held
// by starting resistance are pinned to kv = 0 (reciprocal pivot and multipliers 0).
void FactorChain(const TrainModel& m, const TrainState& s, Workspace& ws, double gh) {
  const std::size_t n = m.n_vehicles();
  double* fa = ws.tri_a.data();
  double* ib = ws.tri_b.data();
  double* bc = ws.tri_cp.data();
  const double* M = m.inertia_kg.data();
  const double* C = ws.C_Ns_per_m.data();
  const double* K = ws.K_N_per_m.data();
  const std::uint8_t* stuck = s.stuck.data();
  auto e = [&](std::size_t j) { return gh * C[j] + gh * gh * K[j]; };  // connection j, j + 1
  const std::size_t mid = n / 2, n_top = mid, n_bottom = n - 1 - mid;
  // One row of either sweep. e_left = e_{i-1} and e_right = e_i couple it to its
  // neighbours; the near one leads to the rows already eliminated (left from the
  // top, right from the bottom). carry is the previous row's back-substitution
  // coefficient on entry and this row's on return.
  auto eliminate = [&](std::size_t i, double e_left, double e_right, bool from_top, double& carry) {
    if (stuck[i]) {
      ib[i] = fa[i] = bc[i] = carry = 0.0;
      return;
    }
    const double e_near = from_top ? e_left : e_right, e_far = from_top ? e_right : e_left;
    const double inv = 1.0 / (M[i] + e_left + e_right + e_near * carry);
    ib[i] = inv;
    fa[i] = -e_near * inv;
    bc[i] = carry = -e_far * inv;
  };
  double cp_prev = 0.0, ap_next = 0.0, e_up = 0.0, e_down = 0.0;
  auto top = [&](std::size_t k) {  // row k from the top; e_up = e_{k-1}
    const double e_k = e(k);
    eliminate(k, e_up, e_k, true, cp_prev);
    e_up = e_k;
  };
  auto bottom = [&](std::size_t k) {  // row j = n - 1 - k from the bottom; e_down = e_j
    const std::size_t j = n - 1 - k;
    const double e_jm1 = e(j - 1);
    eliminate(j, e_jm1, e_down, false, ap_next);
    e_down = e_jm1;
  };
  // n_top is n_bottom or n_bottom + 1
  for (std::size_t k = 0; k < n_bottom; ++k) {
    top(k);
    bottom(k);
  }
  if (n_top > n_bottom) top(n_bottom);
  // the middle row: e_up = e_{mid-1}, e_down = e_mid (0 at the ends of the train)
  const double a_m = mid > 0 ? -e_up : 0.0, c_m = mid + 1 < n ? -e_down : 0.0;
  ib[mid] = stuck[mid] ? 0.0 : 1.0 / (M[mid] - a_m - c_m - a_m * cp_prev - c_m * ap_next);
  fa[mid] = a_m;
  bc[mid] = c_m;
}

// Solves W' kv = rhs with the factors of FactorChain; ws.tri_r holds rhs on entry.
void SolveChain(const TrainModel& m, Workspace& ws, double* kv) {
  const std::size_t n = m.n_vehicles();
  const double* fa = ws.tri_a.data();
  const double* ib = ws.tri_b.data();
  const double* bc = ws.tri_cp.data();
  double* r = ws.tri_r.data();
  // n_top is n_bottom or n_bottom + 1 (FactorChain)
  const std::size_t mid = n / 2, n_top = mid, n_bottom = n - 1 - mid;
  double y = 0.0, z = 0.0;  // eliminated right-hand sides of the rows before
  for (std::size_t k = 0; k < n_bottom; ++k) {
    const std::size_t j = n - 1 - k;
    y = r[k] = r[k] * ib[k] - fa[k] * y;
    z = r[j] = r[j] * ib[j] - fa[j] * z;
  }
  if (n_top > n_bottom) y = r[n_bottom] = r[n_bottom] * ib[n_bottom] - fa[n_bottom] * y;
  const double x_mid = (r[mid] - fa[mid] * y - bc[mid] * z) * ib[mid];
  kv[mid] = x_mid;
  double up = x_mid, down = x_mid;
  if (n_top > n_bottom) up = kv[n_bottom] = r[n_bottom] - bc[n_bottom] * up;
  for (std::size_t k = n_bottom; k-- > 0;) {
    const std::size_t j = n - 1 - k;
    up = kv[k] = r[k] - bc[k] * up;
    down = kv[j] = r[j] - bc[j] * down;
  }
}

// rhs_i = F_i - 2 M_i k1v_i (stage 2) + g h (K rx)_i (step_loops.h)
void ChainRhs(const TrainModel& m, Workspace& ws, const kernel::LoopTable& loops, const double* rx,
              const double* k1v, double gh) {
  loops.chain_rhs(m.n_vehicles(), gh, ws.force_N.data(), m.inertia_kg.data(), ws.K_N_per_m.data(), rx, k1v,
                  ws.chain_terms.data(), ws.tri_r.data());
}

double StepRos2(const TrainModel& m, TrainState& s, Workspace& ws, double h) {
  const std::size_t n = m.n_vehicles();
  const double g = 1.0 + 1.0 / std::sqrt(2.0);
  const double gh = g * h;
  // stage 1: W k1 = f(y_n); ws holds f(y_n) and J (kept for a retry)
  const PowerTerms p1 = ws.power_start = ws.power;
  std::copy(ws.force_N.begin(), ws.force_N.end(), ws.force_start_N.begin());
  // the element-wise loops (step_loops.h) four at a time where the processor has AVX2
  const bool avx2 = ConnectionKernelVectorised();
  const kernel::LoopTable& loops = Loops();
  FactorChain(m, s, ws, gh);
  ChainRhs(m, ws, loops, s.v.data(), nullptr, gh);
  SolveChain(m, ws, ws.k1v.data());
  double* k1x = ws.k1x.data();
  double* k1v = ws.k1v.data();
  double* k2x = ws.k2x.data();
  double* k2v = ws.k2v.data();
  double* x1 = ws.x1.data();
  double* v1 = ws.v1.data();
  loops.stage1(n, gh, h, s.x.data(), s.v.data(), k1v, k1x, x1, v1);
  // stage 2: W k2 = f(y_n + h k1) - 2 k1 (J kept from stage 1)
  EvaluateForces(m, s, x1, v1, s.t_s + h, ws, false);
  const PowerTerms p2 = ws.power;
  loops.stage2_rx(n, v1, k1x, k2x);  // rx of stage 2
  ChainRhs(m, ws, loops, k2x, k1v, gh);
  SolveChain(m, ws, k2v);
  // Local error estimate against the embedded first-order solution y_n + h k1:
  // e = h (k1 + k2) / 2. It is held within tolerance on every velocity, on every
  // connection's rate d(delta)/dt (absolutely: tolerance_mps) and, in the units
  // users read, on every connection force: the force error is the deflection
  // and rate errors of the connection times its stiffness and damping (the
  // Jacobian of stage 1). A connection that changes region within the step (runs
  // out of its slack onto the preload ramp, or goes solid) is weighted with the
  // stiffness bound of the region it reaches, and one inside its slack with that of
  // the engagement ahead, so slack run-in is resolved.
  const SolverOptions& o = m.solver;
  const double tol_v = o.tolerance_mps, inv_tol_f = 1.0 / o.force_tolerance_N;
  // the vehicles: errors e = (ex, ev), the new state, and each velocity's error;
  // x1 (stage 2's positions, done with) keeps the positions at the step's start
  double* ex = ws.k3x.data();
  double* ev = ws.k3v.data();
  double* x_start = x1;
  double* ratio = v1;  // and v1 each velocity's error over its tolerance
  const double err_v = loops.update(n, h, gh, tol_v, o.relative_tolerance, k1x, k1v, k2x, k2v, ex, ev, ratio,
                                    x_start, s.x.data(), s.v.data());
  double err_f = 0.0, err_r = 0.0;
  // the connections
  const double* x = s.x.data();
  auto connection = [&](std::size_t j) {
    const std::size_t i = j + 1;
    const ConnectionConstants& gear = m.connection_constants[j];
    const double d0 = x_start[j] - x_start[i] - m.spacing_m[j];
    const double d1 = x[j] - x[i] - m.spacing_m[j];
    double K = ws.K_N_per_m[j];
    const int r0 = GearRegion(gear, d0), r1 = GearRegion(gear, d1);
    if (r1 == 0) {
      // inside the slack the gap decides the run-in to come: weighted with the
      // stiffness of the engagement it leads to
      if (r0 == 0) K = (d1 >= 0.0 ? gear.draft : gear.buff).engagement_bound_N_per_m;
    } else if (r0 != r1) {
      K = std::max(K, StiffnessBound(m.connections[j], d1));
    }
    const double dev = std::abs(ev[i] - ev[j]);
    const double ef = K * std::abs(ex[i] - ex[j]) + ws.C_Ns_per_m[j] * dev;
    // the connection's rate, absolutely: it sets the slack gaps and impact speeds
    err_f = std::max(err_f, ef * inv_tol_f);
    err_r = std::max(err_r, dev / tol_v);
  };
  const std::size_t nc = n - 1;
  std::size_t done = 0;
#if defined(HAULSIM_AVX2_KERNEL)
  if (avx2 && nc >= 4) {
    // four at a time; the connections flagged again (another region reached, or a
    // look-up-table gear) once more one by one: their errors are at least the pass's,
    // and max is exact in any order, so the result is the loop's below
    double* again = ws.error_flags.data();
    std::size_t n_again = 0;
    done = kernel::ConnectionErrorsAvx2(KernelPointers(m.connection_batch), nc, x_start, x, m.spacing_m.data(), ex,
                                        ev, ws.K_N_per_m.data(), ws.C_Ns_per_m.data(), inv_tol_f, tol_v, again,
                                        &n_again, &err_f, &err_r);
    for (std::size_t j = 0; j < done && n_again > 0; ++j)
      if (again[j] != 0.0) connection(j);
  }
#endif
  for (std::size_t j = done; j < nc; ++j) connection(j);
  ws.step_errors = {err_v, err_f, err_r};
  const double err = std::max(err_v, std::max(err_f, err_r));
  // work integrals: the same combination reduces to the trapezoid over the stages
  Accumulate(s.work, p1, 0.5 * h);
  Accumulate(s.work, p2, 0.5 * h);
  return err;
}

void StepRk4(const TrainModel& m, TrainState& s, Workspace& ws, double h) {
  const std::size_t n = m.n_vehicles();
  const PowerTerms p1 = ws.power;
  for (std::size_t i = 0; i < n; ++i) {
    ws.k1x[i] = s.v[i];
    ws.k1v[i] = ws.accel_mps2[i];
    ws.x1[i] = s.x[i] + 0.5 * h * ws.k1x[i];
    ws.v1[i] = s.v[i] + 0.5 * h * ws.k1v[i];
  }
  EvaluateForces(m, s, ws.x1.data(), ws.v1.data(), s.t_s + 0.5 * h, ws, false);
  const PowerTerms p2 = ws.power;
  for (std::size_t i = 0; i < n; ++i) {
    ws.k2x[i] = ws.v1[i];
    ws.k2v[i] = ws.accel_mps2[i];
    ws.x1[i] = s.x[i] + 0.5 * h * ws.k2x[i];
    ws.v1[i] = s.v[i] + 0.5 * h * ws.k2v[i];
  }
  EvaluateForces(m, s, ws.x1.data(), ws.v1.data(), s.t_s + 0.5 * h, ws, false);
  const PowerTerms p3 = ws.power;
  for (std::size_t i = 0; i < n; ++i) {
    ws.k3x[i] = ws.v1[i];
    ws.k3v[i] = ws.accel_mps2[i];
    ws.x1[i] = s.x[i] + h * ws.k3x[i];
    ws.v1[i] = s.v[i] + h * ws.k3v[i];
  }
  EvaluateForces(m, s, ws.x1.data(), ws.v1.data(), s.t_s + h, ws, false);
  const PowerTerms p4 = ws.power;
  for (std::size_t i = 0; i < n; ++i) {
    s.x[i] += h / 6.0 * (ws.k1x[i] + 2.0 * ws.k2x[i] + 2.0 * ws.k3x[i] + ws.v1[i]);
    s.v[i] += h / 6.0 * (ws.k1v[i] + 2.0 * ws.k2v[i] + 2.0 * ws.k3v[i] + ws.accel_mps2[i]);
  }
  Accumulate(s.work, p1, h / 6.0);
  Accumulate(s.work, p2, h / 3.0);
  Accumulate(s.work, p3, h / 3.0);
  Accumulate(s.work, p4, h / 6.0);
}

void StepSymplecticEuler(const TrainModel& m, TrainState& s, Workspace& ws, double h) {
  const PowerTerms p = ws.power;
  for (std::size_t i = 0; i < m.n_vehicles(); ++i) {
    s.v[i] += h * ws.accel_mps2[i];
    s.x[i] += h * s.v[i];
  }
  Accumulate(s.work, p, h);
}

}  // namespace

double Step(const TrainModel& m, TrainState& s, Workspace& ws, double h) {
  switch (m.solver.scheme) {
    case IntegrationScheme::kRosenbrock2: return StepRos2(m, s, ws, h);
    case IntegrationScheme::kRungeKutta4: StepRk4(m, s, ws, h); break;
    case IntegrationScheme::kSymplecticEuler: StepSymplecticEuler(m, s, ws, h); break;
  }
  return 0.0;
}

}  // namespace haulsim
