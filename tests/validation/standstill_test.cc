// Stick/slip at standstill (docs/model.md): the DP train of studies/emergency_stop
// stopped by an emergency application on a grade. Held by its brakes it must stand
// still; released on a grade below its starting resistance (3.5 N/kN) it must stay at
// rest; released on a steeper one it must start.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "engine/forces.h"
#include "io/scenario.h"
#include "validation/test_models.h"

namespace haulsim {
namespace {

const std::string kDp = std::string(HAULSIM_SOURCE_DIR) + "/studies/emergency_stop/dp.toml";

// The emergency stop on a straight 6 km route of constant grade (per mille, + rising),
// the brake released at release_s (never if < 0), run to 400 s, sampled every second.
TripResult StopOnGrade(double grade_per_mille, double release_s, testing::Recorder& rec,
                       const std::vector<std::string>& more = {}) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string route = (dir / "haulsim_standstill_route.csv").string();
  const std::string sched = (dir / "haulsim_standstill_schedule.csv").string();
  {
    std::ofstream r(route);
    r << "position_m,elevation_m,curve_radius_m,speed_limit_kmh\n0,0,0,100\n6000," << 6.0 * grade_per_mille
      << ",0,100\n";
    std::ofstream s(sched);
    s << "time_s,traction,dynamic_brake,brake_reduction_kPa,emergency,independent_brake\n0,0,0,0,1,0\n";
    if (release_s >= 0.0) s << release_s << ",0,0,0,0,0\n";
    s << "400," << "0,0,0," << (release_s >= 0.0 ? 0 : 1) << ",0\n";
  }
  std::vector<std::string> sets = {"route.file=\"" + route + "\"", "driving.schedule_file=\"" + sched + "\"",
                                    "solver.max_time_s=400", "solver.output_interval_s=1"};
  sets.insert(sets.end(), more.begin(), more.end());
  io::ScenarioOptions opts;
  opts.overrides = sets;
  const io::Scenario sc = io::LoadScenario(kDp, opts);
  return RunTrip(sc.model, &rec);
}

// largest movement of any vehicle between samples k0 and k1 (m)
double LargestMove(const testing::Recorder& rec, std::size_t k0, std::size_t k1) {
  double d = 0.0;
  for (std::size_t i = 0; i < rec.x[k0].size(); ++i) d = std::max(d, std::abs(rec.x[k1][i] - rec.x[k0][i]));
  return d;
}

TEST(Standstill, BrakedTrainStandsStillOnAGrade) {
  for (double grade : {-5.0, 5.0}) {
    testing::Recorder rec;
    const TripResult r = StopOnGrade(grade, -1.0, rec);
    ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
    ASSERT_EQ(rec.t.size(), 401u);  // ran to 400 s
    // at rest by 100 s; then 300 s standing: no vehicle moves 0.1 mm, no velocity
    EXPECT_LT(LargestMove(rec, 100, 400), 1e-4) << grade << " per mille";
    // and its state agrees: no velocity, no acceleration, at every sample
    for (std::size_t k = 100; k <= 400; ++k) {
      for (double v : rec.v[k]) ASSERT_EQ(v, 0.0) << grade << " per mille, t = " << rec.t[k];
      for (double a : rec.a[k]) ASSERT_EQ(a, 0.0) << grade << " per mille, t = " << rec.t[k];
    }
    EXPECT_LT(std::abs(r.energy.balance_residual), 1e-6 * r.energy.LargestComponent());
  }
}

TEST(Standstill, ReleasedBelowTheStartingResistanceStaysAtRest) {
  testing::Recorder rec;
  const TripResult r = StopOnGrade(-3.0, 100.0, rec);  // 3 N/kN down, starting resistance 3.5 N/kN
  ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
  ASSERT_EQ(rec.t.size(), 401u);  // ran to 400 s
  for (double v : rec.v[100]) ASSERT_EQ(v, 0.0);
  // the released gears may settle the cars by a fraction of a millimetre; then all stand
  EXPECT_LT(LargestMove(rec, 100, 400), 1e-3);
  for (std::size_t k = 200; k <= 400; ++k)
    for (double v : rec.v[k]) ASSERT_EQ(v, 0.0) << "t = " << rec.t[k];
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-6 * r.energy.LargestComponent());
}

// Whether a vehicle sticks is decided on the rest band (1 mm/s): near rest the
// velocities' local error is held to a tenth of it, whatever tolerance_mps says
// (docs/integration.md, "Error control"). Without that, a velocity tolerance of 2e-4
// m/s or more let a group of wagons leave the band while the released gears settled,
// and the whole train ran away down the 3 per mille grade (658 m by 400 s at 4e-4).
TEST(Standstill, StickDecisionDoesNotDependOnTheVelocityTolerance) {
  for (const char* tol : {"2e-4", "1e-3", "1e-2"}) {
    const std::vector<std::string> loose = {std::string("solver.tolerance_mps=") + tol, "solver.force_tolerance_kN=8"};
    testing::Recorder rec;
    const TripResult r = StopOnGrade(-3.0, 100.0, rec, loose);
    ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
    ASSERT_EQ(rec.t.size(), 401u);
    EXPECT_LT(LargestMove(rec, 100, 400), 1e-3) << "tolerance_mps " << tol;
    for (double v : rec.v[400]) EXPECT_EQ(v, 0.0) << "tolerance_mps " << tol;
    // and on the steeper grade it still starts
    testing::Recorder rec5;
    StopOnGrade(-5.0, 100.0, rec5, loose);
    for (double v : rec5.v[400]) EXPECT_GT(v, 1.0) << "tolerance_mps " << tol;
  }
}

TEST(Standstill, ReleasedAboveTheStartingResistanceStarts) {
  testing::Recorder rec;
  const TripResult r = StopOnGrade(-5.0, 100.0, rec);  // 5 N/kN down: more than 3.5 N/kN holds
  ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
  ASSERT_EQ(rec.t.size(), 401u);  // ran to 400 s
  for (double v : rec.v[100]) ASSERT_EQ(v, 0.0);
  // it rolls away once the brake has released, every vehicle with it
  for (double v : rec.v[400]) EXPECT_GT(v, 1.0);
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-6 * r.energy.LargestComponent());
}


double w_start(const VehicleType& t, double mass) { return t.starting_resistance_ratio * mass * units::kGravity_mps2; }

// One wagon held on a 5 per mille descent by an emergency application, released at
// t_r. Its static limit is the starting resistance (3.5 N/kN) plus the shoe friction
// at rest, BrakeForce(p, 0), with the cylinder falling by the release form of Eq. (6):
//   p(t) = -p_v + (p_0 + p_v) exp(-b_rel (t - t_r)),  p_v = kReleaseVentOffset_Pa,
// (the wagon is its own brake-valve source, so the release reaches it at t_r). It
// must break away at the instant that limit falls below the grade force,
// m g 5e-3, found here by bisection on that closed form.
TEST(Standstill, ReleasedWagonBreaksAwayAtThePredictedInstant) {
  const double mass = 100e3, grade = -5e-3, t_release = 30.0;
  VehicleType w = testing::Wagon(mass);
  TrainModel m = AssembleTrain({w}, {0}, {}, testing::LevelRoute(5000.0, grade));
  m.initial.front_position_m = 1000.0;
  m.initial.speed_mps = {0.0};
  Controls apply, release;
  apply.brake.emergency = true;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0, t_release}, {apply, release});
  m.solver.output_interval_s = 0.01;
  m.solver.max_time_s = 90.0;
  Validate(m);
  testing::Recorder rec;
  const TripResult r = RunTrip(m, &rec);
  ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;

  // the cylinder pressure at the release (sampled at t_r exactly)
  const std::size_t k_r = static_cast<std::size_t>(std::lround(t_release / 0.01));
  ASSERT_NEAR(rec.t[k_r], t_release, 1e-9);
  const double p0 = rec.p[k_r][0];
  ASSERT_GT(p0, 400e3);  // emergency: about 450 kPa
  // standing before the release: held from the first seconds of the application
  for (std::size_t k = k_r / 2; k <= k_r; ++k) ASSERT_EQ(rec.v[k][0], 0.0) << "t = " << rec.t[k];

  const AirBrakeCurves& c = m.air_brake.curves;
  const double beta = c.release_rate_per_s * c.f3_scale, pv = kReleaseVentOffset_Pa;
  const double excess = mass * units::kGravity_mps2 * (-grade - w.starting_resistance_ratio);
  ASSERT_GT(excess, 0.0);
  auto margin = [&](double t) {  // static limit less the grade force: > 0 holds
    const double p = std::max(0.0, -pv + (p0 + pv) * std::exp(-beta * (t - t_release)));
    return BrakeForce(m.vehicles[0].brake, p, 0.0) - excess;
  };
  double lo = t_release, hi = m.solver.max_time_s;
  ASSERT_GT(margin(lo), 0.0);
  ASSERT_LT(margin(hi), 0.0);
  for (int it = 0; it < 100; ++it) (margin(0.5 * (lo + hi)) > 0.0 ? lo : hi) = 0.5 * (lo + hi);
  const double t_pred = 0.5 * (lo + hi);

  // first sample in motion, and the samples about it
  std::size_t k_move = 0;
  for (std::size_t k = k_r; k < rec.t.size() && !k_move; ++k)
    if (rec.v[k][0] != 0.0) k_move = k;
  ASSERT_GT(k_move, 0u) << "never broke away (predicted at " << t_pred << " s)";
  EXPECT_LE(rec.t[k_move - 1], t_pred + 1e-6);
  EXPECT_GE(rec.t[k_move], t_pred - 1e-6);
  // it starts from rest at the instant: velocity then matches a free start at the
  // net acceleration, v ~ a (t - t_pred), to within the brake force still fading
  const double a_start = rec.a[k_move][0];
  EXPECT_GT(rec.v[k_move][0], 0.0);  // downhill (+x is forwards, the route falls)
  EXPECT_LT(rec.v[k_move][0], 2.0 * std::abs(a_start) * (rec.t[k_move] - t_pred) + 1e-6);
  std::printf("breakaway: predicted %.4f s, first motion in the sample at %.2f s\n", t_pred, rec.t[k_move]);
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-6 * r.energy.LargestComponent());
}


// A locomotive whose traction cannot hold it on a 20 per mille ascent rolls back, and
// its traction still pushes forwards (the reverser is set for forward travel): while
// it rolls back, m a = -m g i + F_t + R(|v|), R the Davis resistance opposing the
// motion. (A traction that followed the motion would push it down the hill.)
TEST(Standstill, TractionPushesForwardsOnALocomotiveRollingBack) {
  const double mass = 100e3, grade = 20e-3, Ft = 10e3;
  VehicleType loco = testing::Wagon(mass);
  loco.kind = VehicleKind::kLocomotive;
  loco.loco.traction = ForceEnvelope{Ft, 4.8e6, 0.0, {}};
  loco.loco.notches = 0;
  TrainModel m = AssembleTrain({loco}, {0}, {}, testing::LevelRoute(5000.0, grade));
  m.initial.front_position_m = 2000.0;
  m.initial.speed_mps = {0.0};
  Controls full;
  full.traction = 1.0;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0, 60.0}, {full, full});
  m.solver.output_interval_s = 1.0;
  m.solver.max_time_s = 60.0;
  Validate(m);
  ASSERT_GT(mass * units::kGravity_mps2 * grade - Ft, w_start(loco, mass));
  testing::Recorder rec;
  const TripResult r = RunTrip(m, &rec);
  ASSERT_NE(r.status, TripStatus::kDiverged) << r.message;
  ASSERT_LT(rec.v.back()[0], -0.5);  // it rolled back
  for (std::size_t k = 10; k < rec.t.size(); ++k) {
    const double v = rec.v[k][0];
    ASSERT_LT(v, 0.0);
    const double want = (GravityForce(mass, grade) + Ft + PropulsionResistance(loco.davis, mass, std::abs(v))) / mass;
    EXPECT_NEAR(rec.a[k][0], want, 1e-9) << "t = " << rec.t[k];
  }
  EXPECT_LT(r.energy.traction, 0.0);  // the train did work against its traction
  // the ledger closes to the integration error (1.3e-5 on the whole case-study trip)
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-5 * r.energy.LargestComponent());
}

}  // namespace
}  // namespace haulsim
