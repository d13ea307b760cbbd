// Two-wagon impact (Sec. 3.2 of [Wu2014]): conservation laws and closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::ImpactModel;
using testing::LinearSpring;
using testing::Recorder;

TEST(Impact, ConservesMomentum) {
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint,
                               IntegrationScheme::kRungeKutta4, IntegrationScheme::kSymplecticEuler}) {
    TrainModel m = ImpactModel(units::KmhToMps(7.0), DraftGearParams{});
    m.solver.scheme = sc;
    Recorder rec;
    const TripResult r = RunTrip(m, &rec);
    ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
    // the impact really happened: a large force, and the struck wagon moves
    EXPECT_GT(r.summary.max_buff_force_N, 500e3);
    EXPECT_GT(rec.v.back()[0], 0.5);
    const double p0 = rec.momentum.front();
    for (double p : rec.momentum) EXPECT_NEAR(p, p0, 1e-9 * std::abs(p0)) << SchemeName(sc);
  }
}

TEST(Impact, EnergyLedgerCloses) {
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint}) {
    for (bool resistance : {false, true}) {
      for (SmoothingShape shape : {SmoothingShape::kLinear, SmoothingShape::kCubic}) {
        DraftGearParams gear;
        gear.smoothing_shape = shape;
        TrainModel m = ImpactModel(units::KmhToMps(6.0), gear, 93e3, resistance);
        m.solver.scheme = sc;
        const TripResult r = RunTrip(m);
        ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
        const EnergyLedger& e = r.energy;
        EXPECT_LT(std::abs(e.balance_residual), 1e-3 * e.LargestComponent())
            << SchemeName(sc) << (shape == SmoothingShape::kCubic ? ", cubic shape" : "");
        // the gears dissipate energy and the kinetic energy falls
        EXPECT_GT(e.draft_gear, 0.0);
        EXPECT_LT(e.kinetic, 0.0);
        if (resistance) {
          EXPECT_GT(e.propulsion_resistance, 0.0);
        }
      }
    }
  }
}

TEST(Impact, LinearSpringPeakForceMatchesClosedForm) {
  const double k = 2.0e7, mass = 93e3, v0 = units::KmhToMps(6.0);
  const double m_red = mass * mass / (mass + mass);
  const double expected = v0 * std::sqrt(k * m_red);
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint,
                               IntegrationScheme::kRungeKutta4}) {
    TrainModel m = ImpactModel(v0, LinearSpring(k), mass, false, 2.5e-4);
    m.solver.scheme = sc;
    const TripResult r = RunTrip(m);
    ASSERT_NE(r.status, TripStatus::kDiverged);
    EXPECT_NEAR(r.summary.max_buff_force_N, expected, 0.005 * expected) << SchemeName(sc);
    // the pair stays coupled and oscillates without loss: the draft peak is the same
    EXPECT_NEAR(r.summary.max_draft_force_N, expected, 0.005 * expected) << SchemeName(sc);
  }
}

// ROS2 on an undamped linear oscillator: with the exact Jacobian one step maps the
// state through R(h A), R(z) = (1 + (1 - 2 gamma) z + (gamma^2 - 2 gamma + 1/2) z^2) /
// (1 - gamma z)^2 (Verwer et al. 1999), and A's eigenvalues are +-i w. In the
// coordinates (w delta, d delta/dt) R(h A) is |R(i w h)| times a rotation, so
// w^2 delta^2 + (d delta/dt)^2 shrinks by |R(i w h)|^2 every step, exactly. Both
// schemes have this R (for a linear problem the midpoint stage changes nothing), with
// gamma = 1 + 1/sqrt(2) (rosenbrock2: 1 - 8.49 (w h)^4 + ...) and gamma = 1 - 1/sqrt(2)
// (rosenbrock2_midpoint: 1 - 0.0074 (w h)^4 + ...): the damping of coupler
// oscillations (docs/integration.md, "rosenbrock2_midpoint"). The pair's centre of mass
// moves uniformly and the spring's Jacobian is exact, so nothing else is in it.
TEST(Impact, Ros2DampsALinearOscillatorByItsStabilityFunction) {
  const double k = 2.0e7, mass = 93e3, v0 = units::KmhToMps(6.0);
  const double w = std::sqrt(k / (mass * mass / (mass + mass)));
  for (double h : {2e-3, 5e-3, 1e-2}) {
    double lost[2] = {0.0, 0.0};  // 1 - the amplitude left at the end, per scheme
    for (int scheme = 0; scheme < 2; ++scheme) {
      const double g = 1.0 + (scheme == 0 ? 1.0 : -1.0) / std::sqrt(2.0), a = 1.0 - 2.0 * g,
                   c = g * g - 2.0 * g + 0.5;
      TrainModel m = ImpactModel(v0, LinearSpring(k), mass, false, h);
      m.solver.scheme = scheme == 0 ? IntegrationScheme::kRosenbrock2 : IntegrationScheme::kRosenbrock2Midpoint;
      Recorder rec;
      const TripResult r = RunTrip(m, &rec);
      ASSERT_EQ(r.status, TripStatus::kTimeLimit) << r.message;
      const double y = w * h;
      const double r2 = ((1.0 - c * y * y) * (1.0 - c * y * y) + a * a * y * y) / std::pow(1.0 + g * g * y * y, 2);
      auto norm2 = [&](std::size_t n) {
        const double d = rec.delta[n][0], rate = rec.v[n][1] - rec.v[n][0];
        return w * w * d * d + rate * rate;
      };
      // from the second sample on (the struck wagon starts at rest, and its release is
      // an event of the first step), every sample one step apart
      const std::size_t n0 = 2;
      ASSERT_GT(rec.t.size(), n0 + 100);
      double worst = 0.0;
      for (std::size_t n = n0 + 1; n < rec.t.size(); ++n) {
        ASSERT_NEAR(rec.t[n] - rec.t[n - 1], h, 1e-9 * h) << "h=" << h << " sample " << n;
        const double steps = static_cast<double>(n - n0);
        worst = std::max(worst, std::abs(norm2(n) / norm2(n0) - std::pow(r2, steps)));
      }
      EXPECT_LT(worst, 1e-9) << SchemeName(m.solver.scheme) << " h=" << h;
      const double left = std::sqrt(norm2(rec.t.size() - 1) / norm2(n0));
      lost[scheme] = 1.0 - left;
      std::printf("%s h=%g s, w h=%.4f: |R(i w h)| = %.9f, amplitude left after %zu steps %.6f\n",
                  SchemeName(m.solver.scheme), h, y, std::sqrt(r2), rec.t.size() - 1 - n0, left);
    }
    // rosenbrock2's damping is real: the amplitude falls measurably; the midpoint
    // scheme loses less than a hundredth of that
    EXPECT_GT(lost[0], 1e-3) << "h=" << h;
    EXPECT_GT(lost[1], 0.0) << "h=" << h;
    EXPECT_LT(lost[1], 0.01 * lost[0]) << "h=" << h;
  }
}

TEST(Impact, ImprovedSmoothingPeakAtLeastTraditional) {
  for (double v_kmh : {5.0, 6.0, 7.0}) {
    for (SmoothingShape shape : {SmoothingShape::kLinear, SmoothingShape::kCubic}) {
      DraftGearParams improved, traditional;
      traditional.smoothing = Smoothing::kTraditional;
      improved.smoothing_shape = traditional.smoothing_shape = shape;
      for (double v0 : {0.01, 0.05}) {
        improved.smoothing_velocity_mps = traditional.smoothing_velocity_mps = v0;
        const TripResult a = RunTrip(ImpactModel(units::KmhToMps(v_kmh), improved));
        const TripResult b = RunTrip(ImpactModel(units::KmhToMps(v_kmh), traditional));
        EXPECT_GE(a.summary.max_buff_force_N, b.summary.max_buff_force_N)
            << v_kmh << " km/h, v0 " << v0 << (shape == SmoothingShape::kCubic ? ", cubic shape" : "");
      }
    }
  }
}

TEST(Impact, PeakForceRisesWithSpeed) {
  double last = 0.0;
  for (double v_kmh : {5.0, 6.0, 7.0}) {
    const TripResult r = RunTrip(ImpactModel(units::KmhToMps(v_kmh), DraftGearParams{}));
    EXPECT_GT(r.summary.max_buff_force_N, last) << v_kmh;
    last = r.summary.max_buff_force_N;
  }
}

TEST(Impact, ConvergesAsStepShrinks) {
  // Against a converged reference (step 3.125 us; one at 12.5 us was still 45 N, 3e-5,
  // off the peak, the size of the finest errors here): the error in the dissipated gear
  // energy falls at every halving of the step, and the peak-force error is smaller at the
  // finest step than at the coarsest and ends below 0.5 %. (The peak
  // error is not monotone step by step: the force has a corner at the turning point.)
  const double v0 = units::KmhToMps(7.0);
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint,
                               IntegrationScheme::kRungeKutta4}) {
    TrainModel ref_m = ImpactModel(v0, DraftGearParams{}, 93e3, false, 3.125e-6);
    ref_m.solver.scheme = sc;
    const TripResult ref = RunTrip(ref_m);
    const std::vector<double> steps = sc == IntegrationScheme::kRungeKutta4
                                          ? std::vector<double>{5e-4, 2.5e-4, 1.25e-4}  // RK4 is unstable above ~0.6 ms
                                          : std::vector<double>{2e-3, 1e-3, 5e-4, 2.5e-4};
    std::vector<double> eF, eE;
    for (double h : steps) {
      TrainModel m = ImpactModel(v0, DraftGearParams{}, 93e3, false, h);
      m.solver.scheme = sc;
      const TripResult r = RunTrip(m);
      ASSERT_NE(r.status, TripStatus::kDiverged) << SchemeName(sc) << " h=" << h;
      eF.push_back(std::abs(r.summary.max_buff_force_N - ref.summary.max_buff_force_N));
      eE.push_back(std::abs(r.energy.draft_gear - ref.energy.draft_gear));
      std::printf("%s h=%g peak error %.1f N, gear energy error %.3f J\n", SchemeName(sc), h, eF.back(), eE.back());
    }
    for (std::size_t k = 1; k < eE.size(); ++k) EXPECT_LT(eE[k], eE[k - 1]) << SchemeName(sc) << " step " << steps[k];
    EXPECT_LT(eF.back(), eF.front()) << SchemeName(sc);
    EXPECT_LT(eF.back(), 0.005 * ref.summary.max_buff_force_N) << SchemeName(sc);
  }
}

TEST(Impact, AdaptiveStepConvergesWithTolerance) {
  // adaptive rosenbrock2 (either): tightening the tolerance tightens peak force and gear energy
  const double v0 = units::KmhToMps(7.0);
  TrainModel ref_m = ImpactModel(v0, DraftGearParams{}, 93e3, false, 3.125e-6);
  const TripResult ref = RunTrip(ref_m);
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint}) {
    SCOPED_TRACE(SchemeName(sc));
    std::vector<double> eF, eE;
    std::vector<std::int64_t> steps;
    for (double tol : {1e-3, 1e-4, 1e-5}) {
      TrainModel m = ImpactModel(v0, DraftGearParams{}, 93e3, false, 2e-3);
      m.solver.scheme = sc;
      m.solver.adaptive = true;
      m.solver.tolerance_mps = m.solver.relative_tolerance = tol;
      m.solver.force_tolerance_N = 1e7 * tol;  // the default ratio: 1 kN at 1e-4 m/s
      const TripResult r = RunTrip(m);
      ASSERT_NE(r.status, TripStatus::kDiverged);
      eF.push_back(std::abs(r.summary.max_buff_force_N - ref.summary.max_buff_force_N));
      eE.push_back(std::abs(r.energy.draft_gear - ref.energy.draft_gear));
      steps.push_back(r.summary.steps);
      std::printf("%s tolerance %g: %lld steps, peak error %.2f N, gear energy error %.4f J\n", SchemeName(sc), tol,
                  static_cast<long long>(r.summary.steps), eF.back(), eE.back());
    }
    for (std::size_t k = 1; k < eE.size(); ++k) {
      EXPECT_LT(eE[k], eE[k - 1]);
      EXPECT_LT(eF[k], eF[k - 1]);
      EXPECT_GT(steps[k], steps[k - 1]);  // it works harder for a tighter tolerance
    }
    EXPECT_LT(eF[1], 0.002 * ref.summary.max_buff_force_N);  // the default tolerance
  }
}

}  // namespace
}  // namespace haulsim
