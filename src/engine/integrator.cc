// Time integration of the train (docs/integration.md; measurements in
// docs/integration.md). The state is y = (x, v); the energy work integrals of Eq. (7)
// are integrated alongside with the same scheme.
//
//  * rosenbrock2: the two-stage, L-stable, second-order Rosenbrock method
//    ROS2 of Verwer, Spee, Blom and Hundsdorfer (SIAM J. Sci. Comput. 20, 1999):
//        W k1 = f(y_n),  W k2 = f(y_n + h k1) - 2 k1,  y_{n+1} = y_n + h (3/2 k1 + 1/2 k2)
//    with W = I - gamma h J, gamma = 1 + 1/sqrt(2). J holds the coupler stiffness and
//    damping (the stiff part); ROS2 keeps order 2 for any J (a W-method), so the
//    resistance and traction terms are left out of J. Because the train is a chain,
//    W reduces to one symmetric tridiagonal solve per stage: O(n) per step.
//  * rosenbrock2_midpoint (the default): the same family with the other L-stable gamma,
//    1 - 1/sqrt(2), and the second stage at the step's midpoint (a W-method of order 2:
//    b1 + b2 = 1, b2 alpha21 = 1/2, b2 gamma21 = -gamma with b = (0, 1), alpha21 = 1/2,
//    gamma21 = -gamma), written like rosenbrock2 with k2 - k1 for k2:
//        W k1 = f(y_n),  W k2 = f(y_n + h/2 k1) - k1,  y_{n+1} = y_n + h (k1 + k2).
//    Both have the stability function R(z) = (1 + (1 - 2 gamma) z) / (1 - gamma z)^2.
//    On an oscillation (y = w h) this gamma loses about 0.0037 y^4 of the amplitude a
//    step, rosenbrock2's 4.25 y^4 (docs/integration.md, "rosenbrock2_midpoint").
//    The midpoint stage keeps the second evaluation near the trajectory: at y_n + h k1
//    a stiff component would stand at 1 - 1/gamma = -2.41 times its value, at the
//    midpoint at 1 - 1/(2 gamma) = -0.71 times.
//  * rk4: classical explicit Runge-Kutta.
//  * symplectic_euler: v += h a(x, v), x += h v; the common explicit baseline.
#include <algorithm>
#include <cmath>

#include "engine/chain_solver.h"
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

// The coefficients of the two Rosenbrock-W methods, in the form W k1 = f(y_n),
// W k2 = f(y_n + c2 h k1) - a k1, y_{n+1} = y_n + h (b1 k1 + b2 k2), with the error
// estimate e = y_{n+1} - (y_n + h k1) = (e_c h) (e_w k1 + k2) and the work integrals
// of Eq. (7) by the quadrature h (q1 P(stage 1) + q2 P(stage 2)) that the same
// combination reduces to when P does not depend on y.
struct Ros2Method {
  double gamma_sign;  // gamma = 1 + gamma_sign / sqrt(2), the two L-stable roots
  double c2, a, b1, b2, e_c, e_w, q1, q2;
};
// ROS2 of Verwer et al. (gamma = 1 + 1/sqrt(2)): the trapezoid over the stages.
constexpr Ros2Method kRos2{1.0, 1.0, 2.0, 1.5, 0.5, 0.5, 1.0, 0.5, 0.5};
// rosenbrock2_midpoint (gamma = 1 - 1/sqrt(2)): the midpoint rule.
constexpr Ros2Method kRos2Midpoint{-1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0};

// rhs_i = F_i - a M_i k1v_i (stage 2) + g h (K rx)_i (step_loops.h)
void ChainRhs(const TrainModel& m, Workspace& ws, const kernel::LoopTable& loops, const double* rx,
              const double* k1v, double gh, double a) {
  loops.chain_rhs(m.n_vehicles(), gh, a, ws.force_N.data(), m.inertia_kg.data(), ws.K_N_per_m.data(), rx, k1v,
                  ws.chain_terms.data(), ws.tri_r.data());
}

double StepRos2(const TrainModel& m, TrainState& s, Workspace& ws, double h, const Ros2Method& method) {
  const std::size_t n = m.n_vehicles();
  const double g = 1.0 + method.gamma_sign * (1.0 / std::sqrt(2.0));
  const double gh = g * h;
  // stage 1: W k1 = f(y_n); ws holds f(y_n) and J (kept for a retry)
  const PowerTerms p1 = ws.power_start = ws.power;
  std::copy(ws.force_N.begin(), ws.force_N.end(), ws.force_start_N.begin());
  // the element-wise loops (step_loops.h) four at a time where the processor has AVX2
  const bool avx2 = ConnectionKernelVectorised();
  const kernel::LoopTable& loops = Loops();
  chain::Factor(n, m.inertia_kg.data(), ws.C_Ns_per_m.data(), ws.K_N_per_m.data(), s.stuck.data(), gh, ws.tri);
  ChainRhs(m, ws, loops, s.v.data(), nullptr, gh, method.a);
  chain::Solve(n, ws.tri, ws.tri_r.data(), ws.k1v.data());
  double* k1x = ws.k1x.data();
  double* k1v = ws.k1v.data();
  double* k2x = ws.k2x.data();
  double* k2v = ws.k2v.data();
  double* x1 = ws.x1.data();
  double* v1 = ws.v1.data();
  const double h2 = method.c2 * h;  // stage 2 at y_n + c2 h k1, t_n + c2 h
  loops.stage1(n, gh, h2, s.x.data(), s.v.data(), k1v, k1x, x1, v1);
  // stage 2: W k2 = f(y_n + c2 h k1) - a k1 (J kept from stage 1)
  EvaluateForces(m, s, x1, v1, s.t_s + h2, ws, false);
  const PowerTerms p2 = ws.power;
  loops.stage2_rx(n, method.a, v1, k1x, k2x);  // rx of stage 2
  ChainRhs(m, ws, loops, k2x, k1v, gh, method.a);
  chain::Solve(n, ws.tri, ws.tri_r.data(), k2v);
  // Local error estimate against the embedded first-order solution y_n + h k1:
  // e = h (k1 + k2) / 2 (rosenbrock2), h k2 (rosenbrock2_midpoint). For a linear
  // problem both are R(z) - (1 + z / (1 - gamma z)) times y_n, so the two methods
  // differ in their gamma and in where the nonlinear stage is evaluated only.
  // It is held within tolerance on every velocity, on every
  // connection's rate d(delta)/dt (absolutely: tolerance_mps) and, in the units
  // users read, on every connection force: the force error is the deflection
  // and rate errors of the connection times its stiffness and damping (the
  // Jacobian of stage 1). A connection that changes region within the step (runs
  // out of its slack onto the preload ramp, or goes solid) is weighted with the
  // stiffness bound of the region it reaches, and one inside its slack with that of
  // the engagement ahead, so slack run-in is resolved.
  // With solver.error_estimate = "filtered", the velocity and force criteria read
  // W^-1 e instead: one more solve with the step's factors, W' ev = M ev + g h (K ex),
  // then ex += g h ev. The filter keeps the error of the slow components and damps
  // that of a stiff one by about 1 / (1 + gamma h |lambda|), as the L-stable scheme
  // damps the component itself (the friction band's damping above all). The rate
  // criterion keeps e: the rates set the slack gaps, and filtered it let the gaps
  // drift (the run-in case of tests/validation/convergence_test.cc).
  const SolverOptions& o = m.solver;
  const double tol_v = o.tolerance_mps, inv_tol_f = 1.0 / o.force_tolerance_N;
  // the vehicles: errors e = (ex, ev), the new state, and each velocity's error;
  // x1 (stage 2's positions, done with) keeps the positions at the step's start
  double* ex = ws.k3x.data();
  double* ev = ws.k3v.data();
  double* x_start = x1;
  double* ratio = v1;  // and v1 each velocity's error over its tolerance
  loops.errors(n, h, gh, method.e_c, method.e_w, k1x, k1v, k2x, k2v, ex, ev);
  const double* ev_rate = ev;  // the rate criterion's: e, always
  double gh_filter = 0.0;
  if (o.error_estimate == ErrorEstimate::kFiltered) {
    double* filtered = ws.tri_r.data();
    loops.filter_rhs(n, gh, m.inertia_kg.data(), ws.K_N_per_m.data(), ex, ev, ws.chain_terms.data(), filtered);
    chain::Solve(n, ws.tri, filtered, filtered);
    ev = filtered;
    gh_filter = gh;
  }
  // near rest the stick test decides on the rest band: there the velocities' error is
  // held to a tenth of the band (docs/integration.md, "Error control")
  const double v_near = 10.0 * o.rest_speed_mps, tol_near = std::min(tol_v, 0.1 * o.rest_speed_mps);
  const double err_v = loops.update(n, h, method.b1, method.b2, gh_filter, tol_v, o.relative_tolerance, v_near,
                                    tol_near, k1x, k1v, k2x, k2v, ex, ev, ratio, x_start, s.x.data(), s.v.data());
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
    err_r = std::max(err_r, std::abs(ev_rate[i] - ev_rate[j]) / tol_v);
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
                                        ev, ev_rate, ws.K_N_per_m.data(), ws.C_Ns_per_m.data(), inv_tol_f, tol_v, again,
                                        &n_again, &err_f, &err_r);
    for (std::size_t j = 0; j < done && n_again > 0; ++j)
      if (again[j] != 0.0) connection(j);
  }
#endif
  for (std::size_t j = done; j < nc; ++j) connection(j);
  ws.step_errors = {err_v, err_f, err_r};
  const double err = std::max(err_v, std::max(err_f, err_r));
  // work integrals: the trapezoid over the stages (rosenbrock2), the midpoint rule
  // (rosenbrock2_midpoint)
  if (method.q1 != 0.0) Accumulate(s.work, p1, method.q1 * h);
  Accumulate(s.work, p2, method.q2 * h);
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
    case IntegrationScheme::kRosenbrock2: return StepRos2(m, s, ws, h, kRos2);
    case IntegrationScheme::kRosenbrock2Midpoint: return StepRos2(m, s, ws, h, kRos2Midpoint);
    case IntegrationScheme::kRungeKutta4: StepRk4(m, s, ws, h); break;
    case IntegrationScheme::kSymplecticEuler: StepSymplecticEuler(m, s, ws, h); break;
  }
  return 0.0;
}

}  // namespace haulsim
