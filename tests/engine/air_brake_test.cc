// Air brake, Eqs. (2) to (6) of [Wu2014]: delays, monotone bounded pressures,
// emergency vs service, extra sources, release, and a closed-form stop.
#include "engine/air_brake.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::Recorder;

constexpr double kCarLength = 12.0;

// n wagons standing on a level rig; the schedule applies `cmd` at t = 0 (and
// optionally `later` at t_later).
TrainModel Rig(int n, const std::vector<BrakeSource>& sources, BrakeCommand cmd, double h,
               BrakeCommand later = {}, double t_later = -1.0) {
  VehicleType w = testing::Wagon(100e3);
  w.length_m = kCarLength;
  TrainModel m = AssembleTrain({w}, std::vector<std::uint16_t>(n, 0), std::vector<DraftGearParams>(n - 1),
                               testing::LevelRoute(5000.0));
  m.initial.front_position_m = 3000.0;
  m.initial.speed_mps.assign(n, 0.0);
  m.air_brake.sources = sources;
  Controls c0, c1;
  c0.brake = cmd;
  c1.brake = later;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = t_later > 0 ? ControlSchedule(ScheduleAxis::kTime, {0.0, t_later}, {c0, c1})
                                   : ControlSchedule(ScheduleAxis::kTime, {0.0}, {c0});
  m.solver.step_s = h;
  m.solver.adaptive = false;
  m.solver.output_interval_s = h;
  m.driving.driver.control_interval_s = h;
  m.solver.max_time_s = 60.0;
  Validate(m);
  return m;
}

BrakeCommand Service(double kPa) {
  BrakeCommand b;
  b.reduction_Pa = kPa * 1e3;
  return b;
}
BrakeCommand Emergency() {
  BrakeCommand b;
  b.emergency = true;
  return b;
}

// first sample time at which each car's pressure is >= level (inf if never)
std::vector<double> TimeTo(const Recorder& rec, double level) {
  std::vector<double> out(rec.p.front().size(), INFINITY);
  for (std::size_t k = 0; k < rec.t.size(); ++k)
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i]) && rec.p[k][i] >= level) out[i] = rec.t[k];
  return out;
}

TEST(AirBrake, HeadEndDelaysFollowEquation3WithinOneStep) {
  const double h = 0.01;
  const TrainModel m = Rig(120, {BrakeSource{0, 0.4}}, Service(170), h);
  Recorder rec;
  RunTrip(m, &rec);
  const double v_air = m.air_brake.curves.propagation_speed(170e3);
  const std::vector<double> first = TimeTo(rec, 1e-9);
  for (int i = 0; i < 120; ++i) {
    const double expected = 0.4 + i * kCarLength / v_air;  // t_dL + s_i / v_air
    EXPECT_GE(first[i], expected - 1e-9) << "car " << i;
    EXPECT_LE(first[i], expected + h + 1e-9) << "car " << i;
  }
}

TEST(AirBrake, DpAndEotDelaysAreTheMinimumOverSources) {
  const double h = 0.01;
  const std::vector<BrakeSource> src = {{0, 0.0}, {56, 1.0}, {119, 1.5}};
  const TrainModel m = Rig(120, src, Service(100), h);
  Recorder rec;
  RunTrip(m, &rec);
  const double v_air = m.air_brake.curves.propagation_speed(100e3);
  const std::vector<double> first = TimeTo(rec, 1e-9);
  for (int i = 0; i < 120; ++i) {
    double expected = INFINITY;
    for (const BrakeSource& s : src) expected = std::min(expected, s.delay_s + std::abs(i - s.vehicle) * kCarLength / v_air);
    EXPECT_GE(first[i], expected - 1e-9) << "car " << i;
    EXPECT_LE(first[i], expected + h + 1e-9) << "car " << i;
  }
}

TEST(AirBrake, PressuresRiseMonotonicallyAndNeverExceedPmax) {
  for (BrakeCommand cmd : {Service(50), Service(120), Service(170), Emergency()}) {
    const TrainModel m = Rig(60, {BrakeSource{0, 0.0}, BrakeSource{30, 1.0}}, cmd, 0.02);
    const double p_max =
        cmd.emergency ? m.air_brake.curves.emergency_max_pressure_Pa : m.air_brake.curves.max_pressure(cmd.reduction_Pa);
    Recorder rec;
    RunTrip(m, &rec);
    for (std::size_t k = 1; k < rec.t.size(); ++k) {
      for (std::size_t i = 0; i < rec.p[k].size(); ++i) {
        ASSERT_GE(rec.p[k][i], rec.p[k - 1][i]) << "car " << i << " t " << rec.t[k];
        ASSERT_LE(rec.p[k][i], p_max) << "car " << i;
      }
    }
    EXPECT_GT(rec.p.back().back(), 0.9 * p_max);  // and they do get there
  }
}

TEST(AirBrake, EmergencyReachesAPressureSoonerThanFullService) {
  const std::vector<BrakeSource> lead = {BrakeSource{0, 0.0}};
  Recorder fs, em;
  RunTrip(Rig(120, lead, Service(170), 0.02), &fs);
  RunTrip(Rig(120, lead, Emergency(), 0.02), &em);
  for (double level : {50e3, 130e3, 300e3, 400e3}) {
    const std::vector<double> a = TimeTo(fs, level), b = TimeTo(em, level);
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT(b[i], a[i]) << "car " << i << " level " << level;
  }
}

TEST(AirBrake, MoreSourcesNeverLengthenADelay) {
  const std::vector<double> s = BrakePipePositions(std::vector<double>(150, 13.0));
  const std::vector<std::vector<BrakeSource>> configs = {
      {{0, 0.0}}, {{0, 0.0}, {74, 1.2}}, {{0, 0.0}, {74, 1.2}, {149, 2.0}}, {{0, 0.0}, {37, 0.8}, {74, 1.2}, {149, 2.0}}};
  for (double v_air : {150.0, 190.0, 250.0}) {
    for (std::size_t c = 1; c < configs.size(); ++c) {
      for (std::size_t i = 0; i < s.size(); ++i) {
        EXPECT_LE(SignalDelay(configs[c], s, i, v_air), SignalDelay(configs[c - 1], s, i, v_air)) << i;
      }
    }
  }
}

TEST(AirBrake, ReleaseEmptiesEveryCylinder) {
  for (BrakeCommand cmd : {Service(170), Emergency()}) {
    TrainModel m = Rig(120, {BrakeSource{0, 0.0}}, cmd, 0.05, BrakeCommand{}, 30.0);
    m.solver.max_time_s = 150.0;
    Recorder rec;
    RunTrip(m, &rec);
    // applied before the release, empty at the end
    const std::size_t k30 = static_cast<std::size_t>(29.0 / 0.05);
    for (double p : rec.p[k30]) EXPECT_GT(p, 100e3);
    for (double p : rec.p.back()) EXPECT_EQ(p, 0.0);
  }
}

TEST(AirBrake, SingleVehicleStopsAtTheClosedFormDistance) {
  // one wagon, no resistance, constant shoe friction mu: the lead's own valve applies
  // with no delay, so F(t) = F_max (1 - exp(-beta t)) and
  //   v(t) = v0 - A (t - (1 - e^{-beta t}) / beta),   A = F_max / m
  //   x(t) = v0 t - A (t^2/2 - t/beta + (1 - e^{-beta t}) / beta^2)
  VehicleType w = testing::Wagon(100e3, false);
  w.brake.friction = ShoeFriction{0.3, 1.0, 100.0, 1.0, 100.0, 1.0};  // mu = 0.3 everywhere
  const double v0 = 20.0;
  TrainModel m = AssembleTrain({w}, {0}, {}, testing::LevelRoute(5000.0));
  m.initial.front_position_m = 100.0;
  m.initial.speed_mps = {v0};
  Controls c;
  c.brake = Service(170);
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0}, {c});
  m.solver.max_time_s = 600.0;
  m.solver.output_interval_s = 0.01;
  m.driving.driver.control_interval_s = 0.01;
  Validate(m);
  const TripResult r = RunTrip(m);
  ASSERT_EQ(r.status, TripStatus::kStopped) << r.message;

  const AirBrakeCurves& cv = m.air_brake.curves;
  const double p_max = cv.max_pressure(170e3), beta = cv.charging_rate(170e3);
  const BrakeRigging& g = w.brake;
  const double A = BrakeForce(g, p_max, 1.0) / w.mass_kg;
  auto v = [&](double t) { return v0 - A * (t - (1 - std::exp(-beta * t)) / beta); };
  double lo = 0.0, hi = 1000.0;  // stop time by bisection on the closed-form v(t)
  for (int k = 0; k < 200; ++k) (v(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  const double ts = 0.5 * (lo + hi);
  const double xs = v0 * ts - A * (ts * ts / 2 - ts / beta + (1 - std::exp(-beta * ts)) / (beta * beta));
  EXPECT_NEAR(r.summary.stopping_distance_m, xs, 0.005 * xs);
  EXPECT_NEAR(r.summary.trip_time_s, ts, 0.02 * ts);
  // and the air brake took the kinetic energy
  EXPECT_NEAR(r.energy.air_brake, 0.5 * w.mass_kg * v0 * v0, 1e-3 * 0.5 * w.mass_kg * v0 * v0);
}

TEST(AirBrake, SmallerReductionsNeverReleasePartially) {
  // 120 valves release directly: 170 -> 100 -> 140 kPa keeps the 170 kPa application,
  // and after an emergency nothing but a release acts
  AirBrakeParams p;
  const std::vector<double> s = BrakePipePositions(std::vector<double>(10, 12.0));
  AirBrakeState st;
  ApplyBrakeCommand(p, s, Service(170), 0.0, st);
  const double p_full = CylinderPressure(p.curves, st.cylinders[9], 100.0);
  ApplyBrakeCommand(p, s, Service(100), 100.0, st);
  ApplyBrakeCommand(p, s, Service(140), 110.0, st);
  EXPECT_GE(CylinderPressure(p.curves, st.cylinders[9], 200.0), p_full);
  BrakeCommand em = Emergency();
  ApplyBrakeCommand(p, s, em, 300.0, st);
  const double p_em = CylinderPressure(p.curves, st.cylinders[9], 400.0);
  EXPECT_GT(p_em, p_full);
  ApplyBrakeCommand(p, s, Service(170), 400.0, st);  // the emergency is lifted but the reduction stays
  ApplyBrakeCommand(p, s, Service(200), 410.0, st);
  EXPECT_GE(CylinderPressure(p.curves, st.cylinders[9], 500.0), p_em);
  ApplyBrakeCommand(p, s, BrakeCommand{}, 500.0, st);  // release
  EXPECT_EQ(CylinderPressure(p.curves, st.cylinders[9], 700.0), 0.0);
}

// An emergency phase keeps its pressure at the end of the first stage (set once when
// the phase is added); the pressures are those of the phase computing it afresh, to the
// bit, before, at and after the end of the first stage, from empty and from a service
// application.
TEST(AirBrake, EmergencyFirstStageEndKeptWithThePhaseIsTheSame) {
  AirBrakeParams p;
  const std::vector<double> s = BrakePipePositions(std::vector<double>(10, 12.0));
  for (const bool after_service : {false, true}) {
    AirBrakeState st;
    if (after_service) ApplyBrakeCommand(p, s, Service(100), 0.0, st);
    ApplyBrakeCommand(p, s, Emergency(), 20.0, st);
    int checked = 0;
    for (const CylinderState& cyl : st.cylinders) {
      const BrakePhase& kept = cyl.phases[cyl.count - 1];
      ASSERT_TRUE(kept.emergency);
      ASSERT_TRUE(kept.has_first_stage_end);
      BrakePhase fresh = kept;
      fresh.has_first_stage_end = false;
      const double t1 = p.curves.emergency_first_stage_time_s;
      for (double dt : {0.0, 0.5 * t1, t1, t1 + 1e-9, t1 + 0.3, t1 + 5.0, t1 + 60.0}) {
        const double t = kept.t0 + dt;
        const double a = PhasePressure(p.curves, kept, t), b = PhasePressure(p.curves, fresh, t);
        ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "t - t0 = " << dt << ": " << a << " against " << b;
        ++checked;
      }
      EXPECT_GT(kept.first_stage_end_Pa, 0.0);
    }
    EXPECT_EQ(checked, 70);
  }
}

TEST(AirBrake, IndependentBrakeActsOnLocomotivesOnlyWithoutDelay) {
  // a locomotive and 10 wagons standing; the independent brake at 0.5 from t = 0
  VehicleType loco = testing::Wagon(100e3);
  loco.name = "loco";
  loco.kind = VehicleKind::kLocomotive;
  std::vector<std::uint16_t> seq = {0};
  seq.insert(seq.end(), 10, 1);
  TrainModel m = AssembleTrain({loco, testing::Wagon(100e3)}, seq, std::vector<DraftGearParams>(10),
                               testing::LevelRoute(5000.0));
  m.initial.front_position_m = 3000.0;
  m.initial.speed_mps.assign(m.n_vehicles(), 0.0);
  Controls c;
  c.brake.independent = 0.5;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0}, {c});
  m.solver.output_interval_s = 0.1;
  m.driving.driver.control_interval_s = 0.1;
  m.solver.max_time_s = 20.0;
  Validate(m);
  Recorder rec;
  RunTrip(m, &rec);
  const AirBrakeCurves& cv = m.air_brake.curves;
  const double target = 0.5 * cv.independent_max_pressure_Pa;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    // the first-order rise of the locomotive, no delay; wagons stay released
    const double expected = target * (1.0 - std::exp(-cv.independent_rate_per_s * rec.t[k]));
    EXPECT_NEAR(rec.p[k][0], expected, 1e-6 * target) << "t = " << rec.t[k];
    for (std::size_t i = 1; i < rec.p[k].size(); ++i) EXPECT_EQ(rec.p[k][i], 0.0);
  }
}

TEST(AirBrake, ValidationNamesTheProblem) {
  AirBrakeParams p;
  EXPECT_EQ(ValidateAirBrake(p, 10), "");
  p.curves.propagation_speed = PiecewiseLinear({50e3, 170e3}, {0.0, 190.0});
  EXPECT_NE(ValidateAirBrake(p, 10).find("f1"), std::string::npos);
  p = AirBrakeParams{};
  p.curves.max_pressure = PiecewiseLinear({50e3, 170e3}, {300e3, 200e3});
  EXPECT_NE(ValidateAirBrake(p, 10).find("non-monotone"), std::string::npos);
  p = AirBrakeParams{};
  p.sources = {BrakeSource{0, 0.0}, BrakeSource{10, 1.0}};
  EXPECT_NE(ValidateAirBrake(p, 10).find("outside the consist"), std::string::npos);
  EXPECT_NE(ValidateBrakeCommand(AirBrakeCurves{}, Service(700)).find("cannot exceed the brake-pipe pressure"),
            std::string::npos);
}

}  // namespace
}  // namespace haulsim
