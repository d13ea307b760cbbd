// The engine hook of `haulsim drive`: driving.mode = kExternal. TripObserver::OnControl
// is asked at every driver action (the control grid) and only then; its controls are
// recorded at that instant; returning false ends the trip there; and the record,
// replayed as a time schedule, gives a bit-identical trip.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "io/csv.h"
#include "io/scenario.h"
#include "validation/test_models.h"

namespace haulsim {
namespace {

const std::string kTrip = std::string(HAULSIM_SOURCE_DIR) + "/studies/tdeas_case/trip.toml";

// A scripted "person": power, less power, dynamic brake, an air application, a
// release, full power again; ends the trip at t_end (still moving).
struct Desk : testing::Recorder {
  double t_end = 600.0;
  std::vector<double> asked;
  bool OnControl(const TrainModel&, const TrainState& s, const Workspace&, Controls& c) override {
    asked.push_back(s.t_s);
    if (s.t_s >= t_end) return false;
    if (s.t_s == 0.0) c.traction = 1.0;
    if (s.t_s == 200.0) c.traction = 0.75;
    if (s.t_s == 350.0) c = Controls{0.0, 0.25, {}};
    if (s.t_s == 420.5) c.brake.reduction_Pa = 50e3;
    if (s.t_s == 440.0) c.brake.reduction_Pa = 0.0;
    if (s.t_s == 500.0) c = Controls{1.0, 0.0, {}};
    return true;
  }
};

TEST(ExternalDrive, AskedOnTheControlGridAndEndedByTheDesk) {
  io::Scenario sc = io::LoadScenario(kTrip, {{"solver.output_interval_s=5"}});
  sc.model.driving.mode = DrivingMode::kExternal;
  Desk desk;
  const TripResult r = RunTrip(sc.model, &desk);
  ASSERT_EQ(r.status, TripStatus::kStopped) << r.message;
  EXPECT_EQ(r.message, "the driver ended the trip");
  EXPECT_EQ(r.summary.trip_time_s, 600.0);
  const double dt = sc.model.driving.driver.control_interval_s;
  ASSERT_EQ(desk.asked.size(), static_cast<std::size_t>(600.0 / dt) + 1);
  for (std::size_t k = 0; k < desk.asked.size(); ++k) ASSERT_EQ(desk.asked[k], static_cast<double>(k) * dt);
  // the record: one entry per change, at the instant the desk set it
  const std::vector<double> want = {0.0, 200.0, 350.0, 420.5, 440.0, 500.0};
  EXPECT_EQ(r.controls.time_s, want);
  EXPECT_EQ(r.controls.controls[3].brake.reduction_Pa, 50e3);

  // replayed through the schedule CSV, as `haulsim run` does: the same trip, bit for bit
  const std::string csv = (std::filesystem::temp_directory_path() / "haulsim_external_replay.csv").string();
  io::WriteScheduleCsv(csv, r.controls, "external_drive_test");
  TrainModel replay = sc.model;
  replay.driving.mode = DrivingMode::kSchedule;
  replay.driving.schedule = io::ReadScheduleCsv(csv);
  replay.solver.max_time_s = r.summary.trip_time_s;
  std::filesystem::remove(csv);
  testing::Recorder b;
  const TripResult rb = RunTrip(replay, &b);
  EXPECT_EQ(rb.status, TripStatus::kTimeLimit);
  ASSERT_EQ(desk.t.size(), b.t.size());
  for (std::size_t k = 0; k < b.t.size(); ++k) {
    ASSERT_EQ(desk.x[k], b.x[k]) << "sample " << k;
    ASSERT_EQ(desk.v[k], b.v[k]) << "sample " << k;
    ASSERT_EQ(desk.F[k], b.F[k]) << "sample " << k;
    ASSERT_EQ(desk.p[k], b.p[k]) << "sample " << k;
  }
  EXPECT_EQ(r.summary.steps, rb.summary.steps);
  EXPECT_EQ(r.summary.max_draft_force_N, rb.summary.max_draft_force_N);
  EXPECT_EQ(r.summary.max_buff_force_N, rb.summary.max_buff_force_N);
  EXPECT_EQ(r.energy.traction, rb.energy.traction);
}

TEST(ExternalDrive, OtherModesNeverAsk) {
  io::Scenario sc = io::LoadScenario(kTrip, {{"solver.max_time_s=60"}});
  Desk desk;
  RunTrip(sc.model, &desk);  // the automatic driver
  EXPECT_TRUE(desk.asked.empty());
}

}  // namespace
}  // namespace haulsim
