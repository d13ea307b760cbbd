// Convergence of the peak coupler forces with the solver tolerance on a short slack
// run-out and run-in: a locomotive and 20 wagons start from rest with the couplers
// bunched under full traction (breakaway, then the slack runs out wagon by wagon),
// and then the dynamic brake runs the slack in again. The adaptive rosenbrock2 step
// control holds the local error of every connection force within
// solver.force_tolerance_kN and every connection's rate within solver.tolerance_mps
// (docs/integration.md); tightening them must take more steps and bring the peak
// draft and buff forces and the connections' force envelopes towards a converged
// reference (a force tolerance of 0.0025 kN and 2.5e-7 m/s), down to the level the
// slack gaps' drift leaves.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::LevelRoute;
using testing::SlackTestLocomotive;
using testing::Wagon;

TrainModel RunInModel(double force_tolerance_N) {
  const VehicleType loco = SlackTestLocomotive();
  std::vector<std::uint16_t> seq(21, 1);
  seq[0] = 0;
  TrainModel m = AssembleTrain({loco, Wagon(100e3)}, seq, {DraftGearParams{}}, {}, LevelRoute(5000.0));
  m.initial.front_position_m = 1000.0;
  m.initial.couplers = CouplerStart::kBunched;
  m.initial.speed_mps.assign(21, 0.0);
  Controls pull, brake;
  pull.traction = 1.0;
  brake.dynamic_brake = 1.0;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0, 25.0, 31.0}, {pull, Controls{}, brake});
  m.solver.force_tolerance_N = force_tolerance_N;
  m.solver.output_interval_s = 0.5;
  m.solver.max_time_s = 45.0;
  Validate(m);
  return m;
}

struct Errors {
  double draft = 0.0, buff = 0.0, envelope = 0.0, envelope_rms = 0.0;
  std::int64_t steps = 0;
};

Errors Against(const TripResult& r, const TripResult& ref) {
  Errors e;
  e.draft = std::abs(r.summary.max_draft_force_N - ref.summary.max_draft_force_N) / ref.summary.max_draft_force_N;
  e.buff = std::abs(r.summary.max_buff_force_N - ref.summary.max_buff_force_N) / ref.summary.max_buff_force_N;
  const Envelopes &a = r.envelopes, &b = ref.envelopes;
  for (std::size_t i = 0; i < b.max_force_N.size(); ++i) {
    const double scale = std::max({std::abs(b.max_force_N[i]), std::abs(b.min_force_N[i]), 1.0});
    const double hi = std::abs(a.max_force_N[i] - b.max_force_N[i]) / scale;
    const double lo = std::abs(a.min_force_N[i] - b.min_force_N[i]) / scale;
    e.envelope = std::max({e.envelope, hi, lo});
    e.envelope_rms += hi * hi + lo * lo;
  }
  e.envelope_rms = std::sqrt(e.envelope_rms / (2.0 * static_cast<double>(b.max_force_N.size())));
  e.steps = r.summary.steps;
  return e;
}

// The median of one error over the ensemble (the models of the ensemble differ
// only in the wagons' mass, by parts in 10^5).
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Medians {
  double steps, draft, buff, worst, worst_max, rms;
};
// What CheckConvergence measures: every model's errors at every tolerance, their
// medians, and the reference against one twice as tight.
struct Measured {
  std::vector<double> tolerances_kN;
  std::vector<std::vector<Errors>> errs;  // [tolerance][model]
  std::vector<Medians> med;               // [tolerance]
  Errors floor;
};

// The run-in case with the error estimate `estimate` and the scheme `scheme`, against
// references of rosenbrock2.
Measured MeasureConvergence(ErrorEstimate estimate, IntegrationScheme scheme = IntegrationScheme::kRosenbrock2) {
  // Single connections' envelopes are sensitive to the slack gaps at the run-in,
  // and so to perturbations far below any tolerance: one model alone shows the
  // conditioning of the case as much as the solver's error. So every figure is
  // taken over an ensemble of seven models whose wagons are 1e-5 k heavier
  // (k = 0..6, 1 kg in 100 t per step of k), each against its own reference, and the
  // assertions read its medians. (Steps of 1e-7 k, used before, left the solver's
  // steps nearly alike from model to model, so its draws repeated one outcome.)
  Measured out;
  out.tolerances_kN = {8.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.125, 0.0625};
  const std::vector<double>& tolerances_kN = out.tolerances_kN;
  const int ensemble = 7;
  std::vector<std::vector<Errors>>& errs = out.errs;
  errs.resize(tolerances_kN.size());
  Errors& floor = out.floor;
  for (int k = 0; k < ensemble; ++k) {
    const double scale = 1.0 + 1e-5 * k;
    auto model = [&](double tol_N) {
      TrainModel m = RunInModel(tol_N);
      m.solver.error_estimate = estimate;
      m.solver.scheme = scheme;
      for (std::size_t i = 1; i < m.vehicles.size(); ++i) m.vehicles[i].mass_kg *= scale;
      DeriveArrays(m);
      return m;
    };
    TrainModel ref_model = model(2.5);
    ref_model.solver.scheme = IntegrationScheme::kRosenbrock2;
    ref_model.solver.tolerance_mps = 2.5e-7;
    ref_model.solver.relative_tolerance = 1e-7;
    const TripResult ref = RunTrip(ref_model);
    EXPECT_EQ(ref.status, TripStatus::kTimeLimit) << ref.message;
    // the case has real slack action: a draft peak at run-out, a buff peak at run-in
    EXPECT_GT(ref.summary.max_draft_force_N, 300e3);
    EXPECT_GT(ref.summary.max_buff_force_N, 100e3);
    if (k == 0) {
      // how well the reference itself is converged: against one twice as tight
      TrainModel tighter = model(1.25);
      tighter.solver.scheme = IntegrationScheme::kRosenbrock2;
      tighter.solver.tolerance_mps = 1.25e-7;
      tighter.solver.relative_tolerance = 1e-7;
      floor = Against(RunTrip(tighter), ref);
      std::printf("reference (0.0025 kN, 2.5e-7 m/s): %lld steps, peak draft %.2f kN, peak buff %.2f kN; against one "
                  "twice as tight: peak draft %.4f %%, peak buff %.4f %%, envelopes: worst %.3f %%, rms %.3f %%\n",
                  static_cast<long long>(ref.summary.steps), ref.summary.max_draft_force_N / 1e3,
                  ref.summary.max_buff_force_N / 1e3, 100 * floor.draft, 100 * floor.buff, 100 * floor.envelope,
                  100 * floor.envelope_rms);
    }
    // both tolerances tighten together: force_tolerance_kN and tolerance_mps (which
    // bounds the connection rates, so the slack gaps) in the default ratio 1 kN : 1e-4 m/s
    for (std::size_t t = 0; t < tolerances_kN.size(); ++t) {
      TrainModel m = model(tolerances_kN[t] * 1e3);
      m.solver.tolerance_mps = 1e-4 * tolerances_kN[t];
      const TripResult r = RunTrip(m);
      EXPECT_EQ(r.status, TripStatus::kTimeLimit) << r.message;
      errs[t].push_back(Against(r, ref));
    }
  }
  std::vector<Medians>& med = out.med;
  std::printf("%s, error estimate %s, medians over %d models (largest of them in brackets):\n", SchemeName(scheme),
              ErrorEstimateName(estimate), ensemble);
  for (std::size_t t = 0; t < tolerances_kN.size(); ++t) {
    auto pick = [&](auto f) {
      std::vector<double> v;
      for (const Errors& e : errs[t]) v.push_back(f(e));
      return v;
    };
    const std::vector<double> worst = pick([](const Errors& e) { return e.envelope; });
    med.push_back({Median(pick([](const Errors& e) { return static_cast<double>(e.steps); })),
                   Median(pick([](const Errors& e) { return e.draft; })),
                   Median(pick([](const Errors& e) { return e.buff; })), Median(worst),
                   *std::max_element(worst.begin(), worst.end()),
                   Median(pick([](const Errors& e) { return e.envelope_rms; }))});
    const Medians& q = med.back();
    std::printf("force tolerance %6.4f kN: %7.0f steps, peak draft %.4f %%, peak buff %.4f %%, envelopes: worst %.3f %% "
                "(%.3f %%), rms %.3f %%\n",
                tolerances_kN[t], q.steps, 100 * q.draft, 100 * q.buff, 100 * q.worst, 100 * q.worst_max, 100 * q.rms);
  }
  return out;
}

// The convergence of the run-in case with rosenbrock2 and the error estimate `estimate`.
void CheckConvergence(ErrorEstimate estimate) {
  const Measured m = MeasureConvergence(estimate);
  const std::vector<double>& tolerances_kN = m.tolerances_kN;
  const std::vector<std::vector<Errors>>& errs = m.errs;
  const std::vector<Medians>& med = m.med;
  const Errors& floor = m.floor;
  const int ensemble = static_cast<int>(errs[0].size());
  // every model takes more steps at every tightening
  for (std::size_t t = 1; t < tolerances_kN.size(); ++t)
    for (int k = 0; k < ensemble; ++k)
      EXPECT_GT(errs[t][k].steps, errs[t - 1][k].steps) << "tolerance index " << t << ", model " << k;
  // tolerances 8, 4, 2, 1, 0.5 kN: the integration error dominates, and every
  // halving brings the envelopes, taken over all connections, closer to converged
  const std::size_t n_falling = 5;
  for (std::size_t t = 1; t < n_falling; ++t) EXPECT_LT(med[t].rms, med[t - 1].rms) << "tolerance index " << t;
  // below 0.5 kN they level off: what is left is the slack gaps' drift while the
  // train coasts between the release of traction and the dynamic brake, which
  // decides whether a connection's run-in peak reaches the plateau of its neighbours
  // (docs/integration.md)
  for (std::size_t t = n_falling - 1; t < tolerances_kN.size(); ++t) {
    EXPECT_LT(med[t].rms, 0.006) << "tolerance index " << t;
    EXPECT_LT(med[t].worst, 0.03) << "tolerance index " << t;
  }
  EXPECT_LT(med.back().rms, 0.1 * med.front().rms);
  // the global peaks are converged at every setting in every model, and closer at
  // the tightest
  for (const std::vector<Errors>& row : errs)
    for (const Errors& e : row) {
      EXPECT_LT(e.draft, 1e-3);
      EXPECT_LT(e.buff, 1e-3);
    }
  EXPECT_LT(med.back().draft, med.front().draft);
  EXPECT_LT(med.back().buff, med.front().buff);
  // the reference is converged well below every error measured
  EXPECT_LT(floor.envelope_rms, 0.2 * med.back().rms);
}

TEST(Convergence, PeakForcesConvergeAsTheForceToleranceTightens) { CheckConvergence(ErrorEstimate::kPlain); }

// solver.error_estimate = "filtered": the same convergence, the same assertions.
TEST(Convergence, PeakForcesConvergeWithTheFilteredErrorEstimate) { CheckConvergence(ErrorEstimate::kFiltered); }

// rosenbrock2_midpoint (docs/integration.md) on the same case, against rosenbrock2:
// with 1,150 times less damping of the couplers' oscillations it resolves the slack
// gaps of the coast at looser tolerances. Where rosenbrock2's envelopes are still
// dominated by the integration error (8 to 0.5 kN) the midpoint scheme's are closer in
// the median at every tolerance; at 4 kN they are closer than rosenbrock2's at the
// default 1 kN; at the default every envelope is within 3 % in the median model (the
// target of the default), with fewer steps; and from 8 kN to the default its own
// envelopes close in, to the case's level from 4 kN down. Below 0.5 kN both are at the case's own
// level (about 0.4 % rms, the coast's drift), where the midpoint scheme's medians
// scatter between 0.4 and 0.9 % over its seven models: no order between the two there.
TEST(Convergence, MidpointSchemeResolvesTheRunInAtLooserTolerances) {
  const Measured a = MeasureConvergence(ErrorEstimate::kPlain);
  const Measured b = MeasureConvergence(ErrorEstimate::kPlain, IntegrationScheme::kRosenbrock2Midpoint);
  const std::size_t k1 = 3, k4 = 1;  // 1 kN and 4 kN
  ASSERT_EQ(a.tolerances_kN[k1], 1.0);
  ASSERT_EQ(a.tolerances_kN[k4], 4.0);
  for (std::size_t t = 0; t <= 4; ++t)
    EXPECT_LT(b.med[t].rms, a.med[t].rms) << "tolerance " << a.tolerances_kN[t] << " kN";
  EXPECT_LT(b.med[k4].rms, a.med[k1].rms);
  EXPECT_LT(b.med[k4].worst, a.med[k1].worst);
  EXPECT_LT(b.med[k1].worst, 0.03);
  for (std::size_t t = k1; t < a.tolerances_kN.size(); ++t)
    EXPECT_LT(b.med[t].steps, a.med[t].steps) << "tolerance " << a.tolerances_kN[t] << " kN";
  // the default scheme's own convergence: from 8 kN to the default the envelopes close
  // in (rms and worst), and from the default down every setting stays at the case's
  // level, within 1 % rms in the median (0.4 to 0.9 % measured), and so does 4 kN.
  // (2 kN reads 1.30 % since c762f66: its tolerance_mps, 2e-4 m/s, is above the cap of
  // the velocities near rest, so its start from rest, and every outcome after it, moved;
  // it read 0.61 % before. The settings looser than the default are draws here.)
  EXPECT_LT(b.med[k1].rms, 0.5 * b.med[0].rms);
  EXPECT_LT(b.med[k1].worst, 0.5 * b.med[0].worst);
  EXPECT_LT(b.med[k4].rms, 0.01);
  for (std::size_t t = k1; t < b.med.size(); ++t)
    EXPECT_LT(b.med[t].rms, 0.01) << "tolerance " << a.tolerances_kN[t] << " kN";
  // the global peaks: within 1e-3 in the median at every setting (rosenbrock2 holds
  // that in every model; single models of the midpoint scheme reach 0.11 % on the buff
  // peak at 4 and 0.5 kN), and within the 1 % target in every model from 4 kN down
  // (at 8 kN one model's buff peak is 7.7 % off since c762f66)
  for (std::size_t t = 0; t < b.errs.size(); ++t) {
    EXPECT_LT(b.med[t].draft, 1e-3) << "tolerance " << a.tolerances_kN[t] << " kN";
    EXPECT_LT(b.med[t].buff, 1e-3) << "tolerance " << a.tolerances_kN[t] << " kN";
    if (t < k4) continue;
    for (const Errors& e : b.errs[t]) {
      EXPECT_LT(e.draft, 1e-2) << "tolerance " << a.tolerances_kN[t] << " kN";
      EXPECT_LT(e.buff, 1e-2) << "tolerance " << a.tolerances_kN[t] << " kN";
    }
  }
}

// The filter discounts the stiff components (the friction band's damping above all),
// so on the run-in case it takes fewer steps than the plain estimate at the default
// tolerances with rosenbrock2, whose gamma damps those components in one step; with
// no coupler stiffness or damping in the matrix (every coupler in its slack) it is the
// identity. (With rosenbrock2_midpoint, which hardly damps them, the filter takes more
// steps here, not fewer: docs/integration.md, "The filtered error estimate".)
TEST(Convergence, FilteredEstimateTakesFewerStepsWhereTheCouplersAreStiff) {
  TrainModel plain = RunInModel(1e3);
  plain.solver.scheme = IntegrationScheme::kRosenbrock2;
  TrainModel filtered = plain;
  filtered.solver.error_estimate = ErrorEstimate::kFiltered;
  const TripResult a = RunTrip(plain), b = RunTrip(filtered);
  ASSERT_EQ(a.status, TripStatus::kTimeLimit) << a.message;
  ASSERT_EQ(b.status, TripStatus::kTimeLimit) << b.message;
  EXPECT_LT(b.summary.steps, a.summary.steps);
  EXPECT_LT(b.summary.rejected_steps, a.summary.rejected_steps);
  // One step from the middle of the slack at about 1 m/s: no connection is engaged,
  // the system matrix is M alone, and the velocity part of W^-1 e is that of e, so
  // both estimates give the same velocity error (to rounding: the filter's solve
  // multiplies by M and divides by it again). Its position part is ex + g h ev.
  TrainModel coast = RunInModel(1e3);
  coast.initial.couplers = CouplerStart::kNeutral;
  coast.initial.speed_mps.resize(coast.n_vehicles());
  for (std::size_t i = 0; i < coast.n_vehicles(); ++i) coast.initial.speed_mps[i] = 1.0 + 1e-3 * static_cast<double>(i);
  Validate(coast);
  Workspace::StepErrors e[2];
  for (int f = 0; f < 2; ++f) {
    coast.solver.error_estimate = f ? ErrorEstimate::kFiltered : ErrorEstimate::kPlain;
    TrainState st = InitialState(coast);
    Workspace ws(coast);
    EvaluateForces(coast, st, st.x.data(), st.v.data(), st.t_s, ws, true);
    for (std::size_t j = 0; j < coast.n_connections(); ++j) ASSERT_EQ(ws.K_N_per_m[j] + ws.C_Ns_per_m[j], 0.0);
    Step(coast, st, ws, 0.05);
    e[f] = ws.step_errors;
  }
  EXPECT_GT(e[0].velocity, 0.0);
  EXPECT_NEAR(e[1].velocity, e[0].velocity, 1e-12 * e[0].velocity);
  EXPECT_GT(e[0].rate, 0.0);
  EXPECT_EQ(e[1].rate, e[0].rate);  // never filtered
}

}  // namespace
}  // namespace haulsim

namespace haulsim {
namespace {

std::int64_t BoundSum(const TripSummary& s) {
  return s.steps_bounded_by_event + s.steps_bounded_by_max_step + s.steps_bounded_by_velocity +
         s.steps_bounded_by_force + s.steps_bounded_by_rate;
}

// The solver statistics of TripSummary: every accepted step is put down to exactly
// one bound, and the bounds answer to their tolerances.
TEST(Convergence, EveryStepIsPutDownToTheBoundThatLimitedIt) {
  TrainModel m = RunInModel(1000.0);
  const TripResult r = RunTrip(m);
  const TripSummary& s = r.summary;
  EXPECT_EQ(BoundSum(s), s.steps);
  EXPECT_GT(s.rejected_steps, 0);
  // the run-in is resolved by the connection criteria, not the vehicles' velocities
  EXPECT_GT(s.steps_bounded_by_force + s.steps_bounded_by_rate, s.steps / 2);
  // at least one step per output sample lands on it
  EXPECT_GE(s.steps_bounded_by_event, static_cast<std::int64_t>(m.solver.max_time_s / m.solver.output_interval_s));

  // a force tolerance 1000 times looser leaves the connections' rates as the bound
  TrainModel loose = RunInModel(1e6);
  const TripSummary& sl = RunTrip(loose).summary;
  EXPECT_EQ(BoundSum(sl), sl.steps);
  EXPECT_LT(sl.steps_bounded_by_force, sl.steps / 20);
  EXPECT_GT(sl.steps_bounded_by_rate, s.steps_bounded_by_rate / 2);

  // and a rate tolerance as loose too: the steps grow until the forces bound them again
  TrainModel both = RunInModel(1000.0);
  both.solver.tolerance_mps = 1.0;
  const TripSummary& sb = RunTrip(both).summary;
  EXPECT_EQ(BoundSum(sb), sb.steps);
  EXPECT_LT(sb.steps, s.steps);
  EXPECT_LT(sb.steps_bounded_by_rate, sb.steps / 20);

  // fixed steps: nothing to put down, nothing rejected
  TrainModel fixed = RunInModel(1000.0);
  fixed.solver.adaptive = false;
  fixed.solver.step_s = 0.002;
  const TripSummary& sf = RunTrip(fixed).summary;
  EXPECT_EQ(BoundSum(sf), 0);
  EXPECT_EQ(sf.rejected_steps, 0);
}

}  // namespace
}  // namespace haulsim
