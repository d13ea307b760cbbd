// Automatic driver and control schedules (src/engine/driver.cc, controls.cc).
#include "engine/driver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::Recorder;

TrainModel LocoTrain(Route route) {
  VehicleType loco = testing::Wagon(100e3);
  loco.name = "loco";
  loco.kind = VehicleKind::kLocomotive;
  loco.loco.traction = ForceEnvelope{380e3, 4.8e6, 0.0, {}};
  loco.loco.dynamic_brake = ForceEnvelope{230e3, 4.79e6, units::KmhToMps(10.0), {}};
  std::vector<std::uint16_t> seq = {0, 0};
  seq.insert(seq.end(), 30, 1);
  TrainModel m = AssembleTrain({loco, testing::Wagon(100e3)}, seq, std::vector<DraftGearParams>(seq.size() - 1),
                               std::move(route));
  m.initial.front_position_m = m.route.start_m() + m.train_length_m();
  m.initial.speed_mps.assign(m.n_vehicles(), 0.0);
  m.solver.step_s = 0.005;
  m.solver.output_interval_s = 1.0;
  m.solver.max_time_s = 3600.0;
  return m;
}

TEST(AutoDriver, FollowsSpeedLimitsAndStopsAtTheEnd) {
  // 12 km level: 60 km/h, a 40 km/h zone from 5 to 7 km, then 60 again
  const double k = 1.0 / 3.6;
  Route r({RoutePoint{0, 0, 0, 60 * k}, RoutePoint{5000, 0, 0, 40 * k}, RoutePoint{7000, 0, 0, 60 * k},
           RoutePoint{12000, 0, 0, 60 * k}});
  TrainModel m = LocoTrain(std::move(r));
  Validate(m);
  Recorder rec;
  const TripResult res = RunTrip(m, &rec);
  ASSERT_EQ(res.status, TripStatus::kStopped) << res.message;
  // it reached the line speed, respected every limit (small overshoot allowed: the
  // driver aims 5 km/h below), and stopped short of the end
  EXPECT_GT(res.summary.max_speed_mps, 50 * k);
  EXPECT_LT(res.summary.max_overspeed_mps, 1.0 * k);
  const double front = rec.x.back()[0] + 0.5 * m.length_m[0];
  EXPECT_LT(front, 12000.0);
  EXPECT_GT(front, 11000.0);
  // in the 40 km/h zone (whole train inside) the lead is below 40 km/h
  for (std::size_t s = 0; s < rec.t.size(); ++s) {
    const double lead = rec.x[s][0], rear = rec.x[s].back();
    if (rear > 5000.0 && lead < 7000.0) {
      EXPECT_LT(rec.v[s][0], 40.5 * k) << "t = " << rec.t[s];
    }
  }
  EXPECT_GT(res.energy.dynamic_brake, 0.0);
}

// The speed plan's braking curves in closed form. With no Davis resistance and the
// dynamic brake at its constant-force part (below 75 km/h), the deceleration the
// plan counts on over a constant grade i (< 0 on a descent) is
//   a = (f * 2 * 230 kN + M g i) / M,   f = brake_capability_fraction,
// clamped to [b / 10, b]; v^2 is then linear in distance, v = sqrt(v_cap^2 + 2 a d).
TEST(AutoDriver, SpeedPlanBrakesForALowerLimitWithWhatTheDynamicBrakeGives) {
  const double k = 1.0 / 3.6, s_lim = 10000.0;
  for (double grade : {0.0, -10e-3}) {
    SCOPED_TRACE(grade);
    Route r({RoutePoint{0, 0, 0, 100 * k}, RoutePoint{s_lim, grade * s_lim, 0, 50 * k},
             RoutePoint{15000, grade * 15000, 0, 50 * k}});
    VehicleType loco = testing::Wagon(100e3, false);
    loco.kind = VehicleKind::kLocomotive;
    loco.loco.dynamic_brake = ForceEnvelope{230e3, 4.79e6, units::KmhToMps(10.0), {}};
    std::vector<std::uint16_t> seq = {0, 0};
    seq.insert(seq.end(), 30, 1);
    TrainModel m = AssembleTrain({loco, testing::Wagon(100e3, false)}, seq,
                                 std::vector<DraftGearParams>(seq.size() - 1), std::move(r));
    m.driving.driver.stop_at_end = false;
    const AutoDriverParams& p = m.driving.driver;
    const double M = 32 * 100e3, b = p.planning_deceleration_mps2;
    const double a = std::clamp((p.brake_capability_fraction * 2 * 230e3 + M * units::kGravity_mps2 * grade) / M,
                                0.1 * b, b);
    if (grade < 0.0) {
      ASSERT_LT(a, 0.5 * b);  // the descent, not b, sets the curve
    }
    const BrakingPlan plan = PlanSpeeds(m);
    const double cap = 50 * k - p.speed_margin_mps;
    for (double d : {500.0, 2000.0, 4000.0}) {
      const double want = std::min(100 * k - p.speed_margin_mps, std::sqrt(cap * cap + 2.0 * a * d));
      EXPECT_NEAR(plan.At(s_lim - d), want, 1e-9 * want) << "d = " << d;
    }
    // the whole train inside the lower limit: the limit less the margin
    EXPECT_NEAR(plan.At(s_lim + m.train_length_m() + 100.0), cap, 1e-12);
    EXPECT_NEAR(TargetSpeed(m, plan, s_lim - 2000.0), plan.At(s_lim - 2000.0), 1e-12);
  }
}

TEST(ControlSchedule, PositionScheduleHoldsUntilTheNextKey) {
  Route r({RoutePoint{0, 0, 0, 100 / 3.6}, RoutePoint{20000, 0, 0, 100 / 3.6}});
  TrainModel m = LocoTrain(std::move(r));
  const double start = m.initial.front_position_m;
  Controls power, coast;
  power.traction = 1.0;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kPosition, {0.0, start + 500.0}, {power, coast});
  m.solver.max_time_s = 300.0;
  Validate(m);
  const TripResult res = RunTrip(m);
  ASSERT_NE(res.status, TripStatus::kDiverged);
  ASSERT_GE(res.controls.time_s.size(), 2u);
  EXPECT_EQ(res.controls.controls[0], power);
  EXPECT_EQ(res.controls.controls.back(), coast);
  EXPECT_GT(res.energy.traction, 0.0);
  EXPECT_EQ(ControlSchedule(ScheduleAxis::kTime, {0.0, 10.0}, {power, coast}).At(9.999), power);
  EXPECT_EQ(ControlSchedule(ScheduleAxis::kTime, {0.0, 10.0}, {power, coast}).At(10.0), coast);
  EXPECT_NE(ControlSchedule(ScheduleAxis::kTime, {0.0, 0.0}, {power, coast}).Validate(), "");
}

}  // namespace
}  // namespace haulsim
