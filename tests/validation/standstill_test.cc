// Stick/slip at standstill (docs/model.md): the DP train of studies/emergency_stop
// stopped by an emergency application on a grade. Held by its brakes it must stand
// still; released on a grade below its starting resistance (3.5 N/kN) it must stay at
// rest; released on a steeper one it must start.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/scenario.h"
#include "validation/test_models.h"

namespace haulsim {
namespace {

const std::string kDp = std::string(HAULSIM_SOURCE_DIR) + "/studies/emergency_stop/dp.toml";

// The emergency stop on a straight 6 km route of constant grade (per mille, + rising),
// the brake released at release_s (never if < 0), run to 400 s, sampled every second.
TripResult StopOnGrade(double grade_per_mille, double release_s, testing::Recorder& rec) {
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
  const io::Scenario sc = io::LoadScenario(
      kDp, {{"route.file=\"" + route + "\"", "driving.schedule_file=\"" + sched + "\"", "solver.max_time_s=400",
             "solver.output_interval_s=1"}});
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
    for (std::size_t k = 100; k <= 400; ++k)
      for (double v : rec.v[k]) ASSERT_EQ(v, 0.0) << grade << " per mille, t = " << rec.t[k];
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

}  // namespace
}  // namespace haulsim
