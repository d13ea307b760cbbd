// Draft-gear element, Eq. (1) of [Wu2014]: invariants, not snapshots.
#include "engine/draft_gear.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

namespace haulsim {
namespace {

// Every smoothing approach with every shape of the branch weight.
std::vector<std::pair<Smoothing, SmoothingShape>> Smoothings() {
  std::vector<std::pair<Smoothing, SmoothingShape>> out;
  for (Smoothing sm : {Smoothing::kImproved, Smoothing::kTraditional})
    for (SmoothingShape sh : {SmoothingShape::kLinear, SmoothingShape::kCubic}) out.emplace_back(sm, sh);
  return out;
}

// Work done on the connection over one closed cycle delta(t) = A sin(w t), the
// hysteresis loop area (trapezoid in time, fine steps).
double LoopArea(const DraftGearParams& p, double A, double w, double offset = 0.0) {
  const int n = 20000;
  const double T = 2.0 * M_PI / w, dt = T / n;
  double W = 0.0;
  double prev = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    const double d = offset + A * std::sin(w * t), v = A * w * std::cos(w * t);
    const double P = EvaluateConnection(p, d, v).F_N * v;
    if (k > 0) W += 0.5 * (P + prev) * dt;
    prev = P;
  }
  return W;
}

TEST(DraftGear, DefaultsAreValidAndMatchMt2Figures) {
  DraftGearParams p;
  EXPECT_EQ(ValidateDraftGear(p), "");
  // loading force at full travel with kinetic friction: about 2,270 kN (MT-2 impedance)
  const double d = p.draft.slack_m + p.draft.travel_m - 1e-6;
  const double F = EvaluateConnection(p, d, 1.0).F_N;
  EXPECT_NEAR(F, 2270e3, 0.02 * 2270e3);
}

TEST(DraftGear, NoForceInsideSlack) {
  DraftGearParams p;
  for (double d : {-0.0048, -0.001, 0.0, 0.002, 0.0048})
    for (double v : {-0.5, 0.0, 0.5}) EXPECT_EQ(EvaluateConnection(p, d, v).F_N, 0.0);
}

TEST(DraftGear, LoadingBranchAtOrAboveUnloading) {
  for (auto [sm, shape] : Smoothings()) {
    for (DraftGearModel model : {DraftGearModel::kWedgeSpring, DraftGearModel::kLookupTable}) {
      DraftGearParams p;
      p.smoothing = sm;
      p.smoothing_shape = shape;
      p.model = model;
      for (GearSide* s : {&p.draft, &p.buff}) {
        s->loading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {200e3, 900e3, 2270e3});
        s->unloading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {50e3, 300e3, 600e3});
      }
      ASSERT_EQ(ValidateDraftGear(p), "");
      for (double d = 0.006; d < 0.2; d += 0.003) {
        for (double speed : {1e-4, 0.003, 0.02, 0.3, 2.0}) {
          // draft side: loading means d(delta)/dt > 0
          const double load = EvaluateConnection(p, d, speed).F_N;
          const double unload = EvaluateConnection(p, d, -speed).F_N;
          EXPECT_GE(load, unload) << "draft d=" << d << " v=" << speed;
          // buff side: loading means d(delta)/dt < 0, forces negative
          const double bload = -EvaluateConnection(p, -d, -speed).F_N;
          const double bunload = -EvaluateConnection(p, -d, speed).F_N;
          EXPECT_GE(bload, bunload) << "buff d=" << d << " v=" << speed;
        }
      }
    }
  }
}

TEST(DraftGear, HysteresisLoopAreaIsNonNegative) {
  for (auto [sm, shape] : Smoothings()) {
    DraftGearParams p;
    p.smoothing = sm;
    p.smoothing_shape = shape;
    for (double A : {0.003, 0.02, 0.08, 0.17, 0.19}) {
      for (double w : {0.05, 1.0, 10.0, 40.0}) {
        for (double off : {-0.09, 0.0, 0.09}) {
          EXPECT_GE(LoopArea(p, A, w, off), -1e-6) << "A=" << A << " w=" << w << " off=" << off;
        }
      }
    }
    // a loop through the gear travel dissipates a substantial energy
    EXPECT_GT(LoopArea(p, 0.1, 1.0, 0.08), 10e3);
  }
}

TEST(DraftGear, StoredEnergyIsIntegralOfUnloadedSpring) {
  for (DraftGearModel model : {DraftGearModel::kWedgeSpring, DraftGearModel::kLookupTable}) {
    DraftGearParams p;
    p.model = model;
    for (GearSide* s : {&p.draft, &p.buff}) {
      s->loading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {200e3, 900e3, 2270e3});
      s->unloading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {50e3, 300e3, 600e3});
    }
    // dU/d(delta) must equal the force with friction removed (wedge: w such that mu w = 0)
    for (double d : {0.006, 0.01, 0.05, 0.12, 0.17, 0.18, -0.006, -0.05, -0.17, -0.18}) {
      const double h = 1e-7;
      const double dU = (StoredEnergy(p, d + h) - StoredEnergy(p, d - h)) / (2 * h);
      const GearSide& s = d > 0 ? p.draft : p.buff;
      const double a = std::abs(d);
      double expect;
      if (model == DraftGearModel::kWedgeSpring) {
        expect = SpringForce(s, a) + SolidForce(s, a);
      } else {
        const double u = a - s.slack_m, xe = s.unloading_table.x().back();
        expect = u > xe ? s.unloading_table.y().back() + s.limiting_stiffness_N_per_m * (u - xe) : s.unloading_table(u);
      }
      EXPECT_NEAR(std::abs(dU), expect, 1e-4 * std::max(1.0, expect)) << "d=" << d;
    }
  }
}

TEST(DraftGear, JacobianMatchesFiniteDifferences) {
  for (auto [sm, shape] : Smoothings()) {
    DraftGearParams p;
    p.smoothing = sm;
    p.smoothing_shape = shape;
    for (double d : {0.01, 0.08, 0.175, -0.03, -0.12}) {
      for (double v : {-0.3, -0.008, -0.004, -0.001, 0.004, 0.02, 0.4}) {
        const ConnectionForce f = EvaluateConnection(p, d, v);
        const double hd = 1e-8, hv = 1e-8;
        const double Kfd = (EvaluateConnection(p, d + hd, v).F_N - EvaluateConnection(p, d - hd, v).F_N) / (2 * hd);
        const double Cfd = (EvaluateConnection(p, d, v + hv).F_N - EvaluateConnection(p, d, v - hv).F_N) / (2 * hv);
        EXPECT_NEAR(f.dF_ddelta, Kfd, 1e-4 * std::abs(Kfd) + 1.0) << d << " " << v;
        EXPECT_NEAR(f.dF_dvelocity, Cfd, 1e-4 * std::abs(Cfd) + 1.0) << d << " " << v;
      }
    }
  }
}

// The cubic shape: the same band and end values as the line of Fig. 4, with dw/dq
// continuous. At both band ends the weight's slope goes to zero (no corner), its
// analytic slope is its derivative, it rises monotonically, and outside the band
// it equals the linear shape.
TEST(DraftGear, CubicBranchWeightIsSmoothAtTheBandEnds) {
  for (Smoothing sm : {Smoothing::kImproved, Smoothing::kTraditional}) {
    const double v0 = 0.01;
    const double lo = -v0, hi = sm == Smoothing::kImproved ? 0.0 : v0;
    auto w = [&](double q, SmoothingShape shape, double* slope = nullptr) {
      return BranchWeight(sm, v0, q, slope, shape);
    };
    for (double q : {lo - 0.05, lo - 1e-9, lo, hi, hi + 1e-9, hi + 0.3}) {
      double s_lin = -1.0, s_cub = -1.0;
      EXPECT_EQ(w(q, SmoothingShape::kCubic, &s_cub), w(q, SmoothingShape::kLinear, &s_lin)) << q;
      EXPECT_EQ(s_cub, 0.0) << q;
    }
    // within 1e-6 m/s of either end, the slope is within 1e-3 of zero (the linear
    // shape's is 2 / v0 or 1 / v0 there: a corner)
    const double width = hi - lo;
    for (double q : {lo + 1e-6, hi - 1e-6}) {
      double s_cub = 0.0, s_lin = 0.0;
      w(q, SmoothingShape::kCubic, &s_cub);
      w(q, SmoothingShape::kLinear, &s_lin);
      EXPECT_LT(s_cub, 1e-3 * 6.0 / width) << q;
      EXPECT_GT(s_lin, 0.9 / v0) << q;
    }
    double prev = -1.0;
    for (int i = 1; i < 200; ++i) {
      const double q = lo + width * i / 200.0;
      double slope = 0.0;
      const double x = w(q, SmoothingShape::kCubic, &slope);
      const double h = 1e-9;
      const double fd = (w(q + h, SmoothingShape::kCubic) - w(q - h, SmoothingShape::kCubic)) / (2 * h);
      EXPECT_NEAR(slope, fd, 1e-5 * 6.0 / width) << q;
      EXPECT_GT(x, prev) << q;
      EXPECT_LE(slope, 1.5 * 2.0 / width + 1e-9) << q;  // the steepest point, mid-band
      prev = x;
    }
    // the band's middle: w = 0 for both shapes, slope 1.5 times the line's
    const double mid = 0.5 * (lo + hi);
    double s_mid = 0.0, s_line = 0.0;
    EXPECT_NEAR(w(mid, SmoothingShape::kCubic, &s_mid), 0.0, 1e-15);
    w(mid, SmoothingShape::kLinear, &s_line);
    EXPECT_NEAR(s_mid, 1.5 * s_line, 1e-9 * s_line);
  }
}

TEST(DraftGear, RejectsWedgeAngleAtOrBelowFriction) {
  DraftGearParams p;
  p.buff.mu_static = p.buff.tan_wedge_angle;  // tan(theta) == mu
  const std::string e = ValidateDraftGear(p);
  EXPECT_NE(e.find("buff"), std::string::npos) << e;
  EXPECT_NE(e.find("tan(wedge_angle)"), std::string::npos) << e;
}

}  // namespace
}  // namespace haulsim
