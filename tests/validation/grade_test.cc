// Gravity on grades and starting resistance (docs/model.md).
#include <gtest/gtest.h>

#include <cmath>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::LevelRoute;
using testing::Recorder;
using testing::Wagon;

TrainModel Train(int n, double grade, bool resistance, double v0 = 0.0) {
  std::vector<std::uint16_t> seq(n, 0);
  TrainModel m = AssembleTrain({Wagon(80e3, resistance)}, seq, std::vector<DraftGearParams>(n - 1),
                               LevelRoute(5000.0, grade));
  m.initial.front_position_m = 2500.0;
  m.initial.speed_mps.assign(n, v0);
  m.driving.mode = DrivingMode::kNone;
  m.solver.step_s = 0.002;
  m.solver.output_interval_s = 0.5;
  m.solver.max_time_s = 60.0;
  Validate(m);
  return m;
}

TEST(Grade, AccelerationIsGravityTimesGradeWithoutResistance) {
  for (double grade : {-0.02, -0.005, 0.004, 0.012}) {
    for (double v0 : {0.0, 10.0}) {
      Recorder rec;
      const TripResult r = RunTrip(Train(5, grade, false, v0), &rec);
      ASSERT_NE(r.status, TripStatus::kDiverged);
      ASSERT_GT(rec.a.size(), 10u);
      for (const auto& a : rec.a)
        for (double ai : a) EXPECT_NEAR(ai, -units::kGravity_mps2 * grade, 1e-9) << grade;
      // and the speed follows v0 + a t
      const double t = rec.t.back();
      EXPECT_NEAR(rec.v.back()[0], v0 - units::kGravity_mps2 * grade * t, 1e-6);
    }
  }
}

TEST(Grade, TrainAtRestHeldByStartingResistanceStaysAtRest) {
  // starting resistance 3.5 N/kN holds a 3 per mille grade
  Recorder rec;
  const TrainModel m = Train(10, 0.003, true);
  const TripResult r = RunTrip(m, &rec);
  ASSERT_NE(r.status, TripStatus::kDiverged);
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    for (std::size_t i = 0; i < m.n_vehicles(); ++i) {
      EXPECT_EQ(rec.v[k][i], 0.0);
      EXPECT_EQ(rec.x[k][i], rec.x[0][i]);
    }
  }
  EXPECT_EQ(r.energy.kinetic, 0.0);
}

TEST(Grade, TrainOnGradeSteeperThanStartingResistanceRollsBack) {
  // 5 per mille exceeds 3.5 N/kN: the train must start rolling downhill (backwards)
  Recorder rec;
  const TripResult r = RunTrip(Train(10, 0.005, true), &rec);
  ASSERT_NE(r.status, TripStatus::kDiverged);
  EXPECT_LT(rec.v.back()[0], -0.05);
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-3 * r.energy.LargestComponent());
}

TEST(Grade, MovingTrainComesToRestAndStaysThere) {
  // on a 2 per mille upgrade a slow train stops and is then held (no creeping back)
  Recorder rec;
  TrainModel m = Train(10, 0.002, true, 1.0);
  m.solver.max_time_s = 120.0;
  const TripResult r = RunTrip(m, &rec);
  ASSERT_NE(r.status, TripStatus::kDiverged);
  const std::vector<double>& v_end = rec.v.back();
  for (double v : v_end) EXPECT_EQ(v, 0.0);
  // once all stopped, no vehicle moves backwards
  double min_v = 0.0;
  for (const auto& v : rec.v)
    for (double vi : v) min_v = std::min(min_v, vi);
  EXPECT_GT(min_v, -1e-3);
  EXPECT_LT(std::abs(r.energy.balance_residual), 1e-3 * r.energy.LargestComponent());
}

}  // namespace
}  // namespace haulsim
