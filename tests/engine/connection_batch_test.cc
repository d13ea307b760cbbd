// The batch evaluation of every connection (connection_batch.h) against Eq. (1)
// evaluated one connection at a time: the same numbers to the bit, for every kernel,
// on both sides, in every region of the characteristic, at the edges of the
// smoothing band, for both smoothing approaches, and for the connections the
// vectorised pass hands back (look-up tables, spring exponents other than 1 and 2).
#include "engine/connection_batch.h"

#include "engine/simulation.h"
#include "validation/test_models.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace haulsim {
namespace {

std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// One trip run one by one (as on a processor without AVX2), then with the best
// kernels this processor has.
std::pair<TripResult, TripResult> BothWays(const TrainModel& m) {
  Workspace ws;
  UseScalarConnectionKernels(true);
  TripResult a = RunTrip(m, ws);
  UseScalarConnectionKernels(false);
  TripResult b = RunTrip(m, ws);
  return {std::move(a), std::move(b)};
}

// A train's worth of differing connections (13: not a multiple of the lane count).
std::vector<DraftGearParams> Gears() {
  std::vector<DraftGearParams> g;
  for (int k = 0; k < 13; ++k) {
    DraftGearParams p;
    p.slack_m = 0.004 + 0.001 * k;
    p.slack_draft_fraction = 0.3 + 0.03 * k;
    SplitSlack(p);
    p.smoothing = k % 3 == 1 ? Smoothing::kTraditional : Smoothing::kImproved;
    p.smoothing_shape = k % 4 == 2 || k == 7 ? SmoothingShape::kCubic : SmoothingShape::kLinear;
    p.smoothing_velocity_mps = 0.005 + 0.002 * k;
    p.draft.preload_N = 150e3 + 10e3 * k;
    p.buff.preload_N = 250e3 - 5e3 * k;
    p.draft.engagement_m = 0.002 + 0.0005 * (k % 4);
    p.buff.spring_exponent = k % 2 == 0 ? 2.0 : 1.0;
    p.draft.mu_static = 0.30 + 0.01 * (k % 5);
    p.buff.stribeck_velocity_mps = 0.02 + 0.01 * (k % 3);
    if (k == 5) p.draft.spring_exponent = 1.5;  // through pow: one by one
    if (k == 9) {                                // look-up table: one by one
      p.model = DraftGearModel::kLookupTable;
      for (GearSide* s : {&p.draft, &p.buff}) {
        s->loading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {200e3, 900e3, 2270e3});
        s->unloading_table = PiecewiseLinear({0.0, 0.05, 0.166}, {50e3, 300e3, 600e3});
      }
    }
    EXPECT_EQ(ValidateDraftGear(p), "") << "connection " << k;
    g.push_back(p);
  }
  return g;
}

TEST(ConnectionBatch, EveryKernelGivesEquationOneToTheBit) {
  const std::vector<DraftGearParams> gears = Gears();
  const std::size_t n = gears.size();
  std::vector<ConnectionConstants> c(n);
  for (std::size_t i = 0; i < n; ++i) c[i] = DeriveConnection(gears[i]);
  const ConnectionBatch b = DeriveConnectionBatch(c);
  ASSERT_EQ(b.size(), n);
  EXPECT_EQ(b.scalar, (std::vector<std::size_t>{5, 9}));

  // deflections from deep buff to past solid in draft, through every region
  // boundary of every connection; rates on and about the band edges
  std::vector<double> deflections = {0.0, -0.0, 0.3, -0.3};
  for (double d = -0.2; d <= 0.2; d += 0.00037) deflections.push_back(d);
  for (const ConnectionConstants& k : c) {
    for (const SideConstants* s : {&k.draft, &k.buff}) {
      const double sign = s == &k.draft ? 1.0 : -1.0;
      for (double edge : {s->slack_m, s->slack_m + s->engagement_m, s->slack_m + s->travel_m})
        for (double off : {-1e-9, 0.0, 1e-9}) deflections.push_back(sign * (edge + off));
    }
  }
  std::vector<double> rates = {0.0, -0.0, 1e-6, -1e-6, 0.004, -0.004, 0.05, -0.05, 0.6, -0.6, 3.0, -3.0};
  for (const ConnectionConstants& k : c)
    for (double v : {k.smoothing_velocity_mps, -k.smoothing_velocity_mps, 0.5 * k.smoothing_velocity_mps,
                     -0.5 * k.smoothing_velocity_mps, -0.9 * k.smoothing_velocity_mps, -0.1 * k.smoothing_velocity_mps})
      rates.push_back(v);

  std::vector<double> delta(n), rate(n), ex(n);
  std::vector<double> F[2], dFd[2], dFv[2], F_only[2];
  for (int k = 0; k < 2; ++k) F[k] = dFd[k] = dFv[k] = F_only[k] = std::vector<double>(n);
  std::size_t states = 0;
  for (std::size_t a = 0; a < deflections.size(); ++a) {
    for (std::size_t r = 0; r < rates.size(); ++r) {
      // every connection in its own state: spread the grid over the train
      for (std::size_t i = 0; i < n; ++i) {
        delta[i] = deflections[(a + 7 * i) % deflections.size()];
        rate[i] = rates[(r + 3 * i) % rates.size()];
      }
      const ConnectionKernel kernels[2] = {ConnectionKernel::kBest, ConnectionKernel::kScalar};
      for (int k = 0; k < 2; ++k) {
        EvaluateConnectionBatch(b, c.data(), gears.data(), delta.data(), rate.data(), ex.data(), F[k].data(),
                                dFd[k].data(), dFv[k].data(), kernels[k]);
        EvaluateConnectionBatch(b, c.data(), gears.data(), delta.data(), rate.data(), ex.data(), F_only[k].data(),
                                nullptr, nullptr, kernels[k]);
      }
      for (std::size_t i = 0; i < n; ++i) {
        const ConnectionForce one = EvaluateConnection(gears[i], delta[i], rate[i]);
        for (int k = 0; k < 2; ++k) {
          ASSERT_EQ(Bits(F[k][i]), Bits(one.F_N))
              << "kernel " << k << " connection " << i << " delta " << delta[i] << " rate " << rate[i];
          ASSERT_EQ(Bits(dFd[k][i]), Bits(one.dF_ddelta)) << "kernel " << k << " connection " << i;
          ASSERT_EQ(Bits(dFv[k][i]), Bits(one.dF_dvelocity)) << "kernel " << k << " connection " << i;
          ASSERT_EQ(Bits(F_only[k][i]), Bits(one.F_N)) << "kernel " << k << " connection " << i;
        }
      }
      ++states;
    }
  }
  EXPECT_GT(states, 10000u);
  if (!ConnectionKernelVectorised()) GTEST_LOG_(INFO) << "no AVX2 here: both kernels ran one by one";
}

// The batches that go one by one in whole or in part: fewer than four connections
// (a calibration's impacts), most of them outside the pass (a fitted spring exponent),
// and one-by-one connections among the last n % 4. Each against Eq. (1) evaluated
// one connection at a time, to the bit.
TEST(ConnectionBatch, SmallAndMostlyOneByOneBatchesGiveEquationOneToTheBit) {
  const std::vector<DraftGearParams> all = Gears();
  std::vector<std::vector<DraftGearParams>> trains;
  for (std::size_t n : {1, 2, 3}) trains.emplace_back(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n));
  trains.emplace_back(all.begin(), all.begin() + 6);  // connection 5 (pow) in the last 6 % 4
  std::vector<DraftGearParams> fitted = all;          // every connection outside the pass
  for (DraftGearParams& g : fitted) g.buff.spring_exponent = g.draft.spring_exponent = 1.567;
  trains.push_back(fitted);
  for (const std::vector<DraftGearParams>& gears : trains) {
    const std::size_t n = gears.size();
    std::vector<ConnectionConstants> c(n);
    for (std::size_t i = 0; i < n; ++i) c[i] = DeriveConnection(gears[i]);
    const ConnectionBatch b = DeriveConnectionBatch(c);
    std::vector<double> delta(n), rate(n), ex(n), F(n), dFd(n), dFv(n);
    std::size_t states = 0;
    for (double d = -0.2; d <= 0.2; d += 0.0013) {
      for (double v : {-0.6, -0.03, -0.004, 0.0, 0.002, 0.01, 0.3}) {
        for (std::size_t i = 0; i < n; ++i) {
          delta[i] = d * (1.0 - 0.07 * static_cast<double>(i));
          rate[i] = v * (1.0 + 0.3 * static_cast<double>(i));
        }
        EvaluateConnectionBatch(b, c.data(), gears.data(), delta.data(), rate.data(), ex.data(), F.data(), dFd.data(),
                                dFv.data());
        for (std::size_t i = 0; i < n; ++i) {
          const ConnectionForce one = EvaluateConnection(gears[i], delta[i], rate[i]);
          ASSERT_EQ(Bits(F[i]), Bits(one.F_N)) << n << " connections, connection " << i << " delta " << delta[i];
          ASSERT_EQ(Bits(dFd[i]), Bits(one.dF_ddelta)) << n << " connections, connection " << i;
          ASSERT_EQ(Bits(dFv[i]), Bits(one.dF_dvelocity)) << n << " connections, connection " << i;
        }
        ++states;
      }
    }
    EXPECT_GT(states, 2000u);
  }
}

// A whole trip through both kernels (connection forces, the track and resistance
// passes, the step's error estimate and the divergence guard): a start from rest on a curve
// (vehicles held, then breaking away), a slack run-out under full traction, then a
// run-in under the dynamic brake, with one look-up-table connection and one spring
// exponent of 1.5 in the train. Every output, to the bit.
TEST(ConnectionBatch, TripIsTheSameThroughEitherKernel) {
  const VehicleType loco = testing::SlackTestLocomotive();
  std::vector<DraftGearParams> gears = Gears();
  std::vector<std::uint16_t> seq(gears.size() + 1, 1);
  seq[0] = 0;
  // every connection its own gear of Gears(): tables, pow, both smoothings
  // part of the train on a 400 m curve at the start, then a rising grade
  const double limit = units::KmhToMps(100.0);
  const Route route({RoutePoint{0.0, 0.0, 0.0, limit}, RoutePoint{900.0, 0.0, 400.0, limit},
                     RoutePoint{1100.0, 0.0, 0.0, limit}, RoutePoint{5000.0, 20.0, 0.0, limit}});
  TrainModel m = AssembleTrain({loco, testing::Wagon(100e3)}, seq, gears, route);
  m.initial.front_position_m = 1000.0;
  m.initial.couplers = CouplerStart::kBunched;
  m.initial.speed_mps.assign(seq.size(), 0.0);
  Controls pull, brake;
  pull.traction = 1.0;
  brake.dynamic_brake = 1.0;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0, 20.0, 26.0}, {pull, Controls{}, brake});
  m.solver.max_time_s = 40.0;
  Validate(m);

  // both Rosenbrock schemes (integrator.cc): every element-wise loop of the step
  for (IntegrationScheme sc : {IntegrationScheme::kRosenbrock2, IntegrationScheme::kRosenbrock2Midpoint}) {
    SCOPED_TRACE(SchemeName(sc));
    m.solver.scheme = sc;
    const auto [a, b] = BothWays(m);
    ASSERT_EQ(a.status, b.status) << b.message;
    EXPECT_GT(a.summary.steps, 1000);
    EXPECT_EQ(a.summary.steps, b.summary.steps);
    EXPECT_EQ(a.summary.rejected_steps, b.summary.rejected_steps);
    EXPECT_EQ(Bits(a.summary.max_draft_force_N), Bits(b.summary.max_draft_force_N));
    EXPECT_EQ(Bits(a.summary.max_buff_force_N), Bits(b.summary.max_buff_force_N));
    EXPECT_GT(a.summary.max_draft_force_N, 100e3);  // the slack ran out
    EXPECT_GT(a.summary.max_buff_force_N, 100e3);   // and in again
    EXPECT_EQ(Bits(a.energy.draft_gear), Bits(b.energy.draft_gear));
    EXPECT_EQ(Bits(a.energy.propulsion_resistance), Bits(b.energy.propulsion_resistance));
    EXPECT_EQ(Bits(a.energy.curving_resistance), Bits(b.energy.curving_resistance));
    EXPECT_GT(a.energy.curving_resistance, 0.0);
    // the grade beyond 1,100 m (the track pass, with vehicles crossing route points)
    EXPECT_EQ(Bits(a.energy.gravitational), Bits(b.energy.gravitational));
    EXPECT_NE(a.energy.gravitational, 0.0);
    EXPECT_EQ(Bits(a.energy.kinetic), Bits(b.energy.kinetic));
    for (std::size_t i = 0; i < gears.size(); ++i) {
      EXPECT_EQ(Bits(a.envelopes.max_force_N[i]), Bits(b.envelopes.max_force_N[i])) << "connection " << i;
      EXPECT_EQ(Bits(a.envelopes.min_force_N[i]), Bits(b.envelopes.min_force_N[i])) << "connection " << i;
      EXPECT_EQ(Bits(a.envelopes.max_deflection_m[i]), Bits(b.envelopes.max_deflection_m[i])) << "connection " << i;
    }
  }
  m.solver.scheme = IntegrationScheme::kRosenbrock2;
  if (!ConnectionKernelVectorised()) GTEST_LOG_(INFO) << "no AVX2 here: both trips ran one by one";

  // the divergence guard, both ways: an acceleration limit, then a force limit
  // the trip exceeds
  for (int k = 0; k < 2; ++k) {
    TrainModel g = m;
    if (k == 0) g.solver.max_abs_acceleration_mps2 = 0.05;
    if (k == 1) g.solver.max_abs_force_N = 50e3;
    const auto [da, db] = BothWays(g);
    EXPECT_EQ(da.status, TripStatus::kDiverged) << k;
    EXPECT_EQ(db.status, TripStatus::kDiverged) << k;
    EXPECT_EQ(da.message, db.message);
    EXPECT_NE(db.message.find(k == 0 ? "acceleration" : "force"), std::string::npos) << db.message;
  }
}

// The resistance pass with air-brake forces (BrakingVehiclesAvx2) and the cylinder
// pressures four at a time (CylinderPressuresAvx2, with the four-lane exp where the
// processor has FMA), both ways: a train
// of 15 vehicles (not a multiple of four) with composite and cast-iron shoes and
// differing riggings, rolling at 60 km/h into a service application, a release, an
// emergency with the independent brake, and a stop. Every output, to the bit.
TEST(ConnectionBatch, BrakedTripIsTheSameThroughEitherKernel) {
  VehicleType loco = testing::SlackTestLocomotive();
  VehicleType composite = testing::Wagon(90e3), cast_iron = testing::Wagon(100e3);
  cast_iron.brake.friction = ShoeFriction::CastIron();
  cast_iron.brake.rigging_ratio = 6.5;
  cast_iron.brake.shoes = 4;
  std::vector<std::uint16_t> seq(15, 1);
  seq[0] = 0;
  for (std::size_t i = 2; i < seq.size(); i += 3) seq[i] = 2;
  TrainModel m = AssembleTrain({loco, composite, cast_iron}, seq, std::vector<DraftGearParams>(seq.size() - 1),
                               testing::LevelRoute(8000.0));
  m.initial.front_position_m = 1000.0;
  m.initial.speed_mps.assign(seq.size(), units::KmhToMps(60.0));
  Controls service, released, emergency;
  service.brake.reduction_Pa = 70e3;
  emergency.brake.emergency = true;
  emergency.brake.independent = 1.0;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule =
      ControlSchedule(ScheduleAxis::kTime, {0.0, 1.0, 15.0, 30.0}, {Controls{}, service, released, emergency});
  m.solver.max_time_s = 90.0;
  Validate(m);

  const auto [a, b] = BothWays(m);
  ASSERT_EQ(a.status, b.status) << b.message;
  EXPECT_EQ(a.status, TripStatus::kStopped) << a.message;
  EXPECT_EQ(a.summary.steps, b.summary.steps);
  EXPECT_GT(a.energy.air_brake, 0.0);
  EXPECT_EQ(Bits(a.energy.air_brake), Bits(b.energy.air_brake));
  EXPECT_EQ(Bits(a.energy.propulsion_resistance), Bits(b.energy.propulsion_resistance));
  EXPECT_EQ(Bits(a.energy.draft_gear), Bits(b.energy.draft_gear));
  EXPECT_EQ(Bits(a.energy.kinetic), Bits(b.energy.kinetic));
  EXPECT_EQ(Bits(a.summary.max_cylinder_pressure_Pa), Bits(b.summary.max_cylinder_pressure_Pa));
  EXPECT_EQ(Bits(a.summary.max_buff_force_N), Bits(b.summary.max_buff_force_N));
  for (std::size_t i = 0; i + 1 < seq.size(); ++i)
    EXPECT_EQ(Bits(a.envelopes.min_force_N[i]), Bits(b.envelopes.min_force_N[i])) << "connection " << i;
  if (!ConnectionKernelVectorised()) GTEST_LOG_(INFO) << "no AVX2 here: both trips ran one by one";
}

}  // namespace
}  // namespace haulsim
