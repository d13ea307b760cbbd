// Whole-trip checks on the TDEAS case study (studies/tdeas_case/trip.toml).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include <filesystem>

#include "engine/units.h"
#include "io/csv.h"
#include "io/scenario.h"
#include "validation/test_models.h"

namespace haulsim {
namespace {

const std::string kTrip = std::string(HAULSIM_SOURCE_DIR) + "/studies/tdeas_case/trip.toml";

// the lead's speed against the automatic driver's target, every sample
struct TargetRecorder : TripObserver {
  std::vector<double> t, v, target;
  void OnSample(const TrainModel&, const TrainState& s, const Workspace&) override {
    if (s.driver.plan.v_mps.empty()) return;  // before the driver's first update
    t.push_back(s.t_s);
    v.push_back(s.v[0]);
    target.push_back(s.driver.target_mps);
  }
};

TEST(Trip, WholeTripEnergyLedgerCloses) {
  const io::Scenario sc = io::LoadScenario(kTrip);
  TargetRecorder rec;
  const TripResult r = RunTrip(sc.model, &rec);
  ASSERT_EQ(r.status, TripStatus::kStopped) << r.message;
  const EnergyLedger& e = r.energy;
  // the trip covers the route and does real work
  EXPECT_GT(r.summary.distance_m, 0.95 * sc.model.route.length_m() - sc.model.train_length_m());
  EXPECT_GT(e.traction, 0.0);
  EXPECT_GT(e.dynamic_brake, 0.0);
  EXPECT_GT(e.gravitational, 0.0);  // the route rises ~70 m
  EXPECT_LT(std::abs(e.balance_residual), 1e-3 * e.LargestComponent());
  EXPECT_LT(std::abs(e.balance_residual), 1e-3 * e.traction);
  // the gravitational term equals m g dz of the route's net rise (train at rest at both ends)
  EXPECT_GT(e.draft_gear, 0.0);
  // the paper's driving (its Sec. 4): the dynamic brake corrects the speed, the air
  // brake only stops the train at the end. On the shipped route the dynamic brake at
  // full can hold every descent, so the driver makes no application before the
  // final stop, and none while the dynamic brake was below full.
  EXPECT_EQ(r.summary.applications_before_stop, 0);
  EXPECT_EQ(r.summary.avoidable_applications, 0);
  EXPECT_EQ(r.summary.air_applications, 1);  // the final stop
  EXPECT_GT(e.air_brake, 0.0);
  EXPECT_LE(r.summary.max_overspeed_mps, 0.0);  // never above the limit
  // and within a few km/h of its target until the final stop (the target is the
  // limit less 5 km/h; below it the locomotives may lack the power on an ascent)
  ASSERT_GT(rec.t.size(), 1000u);
  double worst = -1e9;
  for (std::size_t k = 0; k < rec.t.size(); ++k)
    if (rec.t[k] < r.summary.last_application_time_s) worst = std::max(worst, rec.v[k] - rec.target[k]);
  EXPECT_LT(worst, units::KmhToMps(4.0)) << "the lead ran " << worst * 3.6 << " km/h above the target";
}

TEST(Trip, RecordedControlsReplayExactly) {
  io::Scenario sc = io::LoadScenario(kTrip, {{"solver.max_time_s=900", "solver.output_interval_s=5"}});
  testing::Recorder a, b;
  const TripResult ra = RunTrip(sc.model, &a);
  // write the record as CSV and read it back, as `haulsim run --record-controls` does
  const std::string csv = (std::filesystem::temp_directory_path() / "haulsim_replay_test.csv").string();
  io::WriteScheduleCsv(csv, ra.controls);
  TrainModel replay = sc.model;
  replay.driving.mode = DrivingMode::kSchedule;
  replay.driving.schedule = io::ReadScheduleCsv(csv);
  std::filesystem::remove(csv);
  ASSERT_GT(ra.controls.time_s.size(), 10u);  // the driver really moved the handle
  const TripResult rb = RunTrip(replay, &b);
  ASSERT_EQ(a.t.size(), b.t.size());
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    ASSERT_EQ(a.x[k], b.x[k]) << "sample " << k;
    ASSERT_EQ(a.v[k], b.v[k]) << "sample " << k;
    ASSERT_EQ(a.F[k], b.F[k]) << "sample " << k;
  }
  EXPECT_EQ(ra.energy.traction, rb.energy.traction);
  EXPECT_EQ(ra.summary.max_draft_force_N, rb.summary.max_draft_force_N);
}

TEST(Trip, LedgerClosesForEveryScheme) {
  // a 600 s section replayed with each integrator: the residual stays below 0.1 %
  io::Scenario sc = io::LoadScenario(kTrip, {{"solver.max_time_s=600"}});
  const TripResult rec = RunTrip(sc.model);
  TrainModel m = sc.model;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, rec.controls.time_s, rec.controls.controls);
  for (auto [scheme, h] : {std::pair{IntegrationScheme::kRosenbrock2, 5e-3},
                           std::pair{IntegrationScheme::kRosenbrock2Midpoint, 5e-3},
                           std::pair{IntegrationScheme::kRungeKutta4, 5e-4},
                           std::pair{IntegrationScheme::kSymplecticEuler, 5e-4}}) {
    m.solver.scheme = scheme;
    m.solver.step_s = h;
    const TripResult r = RunTrip(m);
    ASSERT_NE(r.status, TripStatus::kDiverged) << SchemeName(scheme) << ": " << r.message;
    EXPECT_LT(std::abs(r.energy.balance_residual), 1e-3 * r.energy.traction) << SchemeName(scheme);
  }
}

TEST(EmergencyStop, LedgerClosesAndDpShortensTheLastCarDelay) {
  const std::string dir = std::string(HAULSIM_SOURCE_DIR) + "/studies/emergency_stop/";
  double delay[3], dist[3];
  int k = 0;
  for (const char* v : {"head_end.toml", "dp.toml", "dp_eot.toml"}) {
    const io::Scenario sc = io::LoadScenario(dir + v);
    const TripResult r = RunTrip(sc.model);
    ASSERT_EQ(r.status, TripStatus::kStopped) << v << ": " << r.message;
    const EnergyLedger& e = r.energy;
    // the air brake took most of the kinetic energy, and the ledger closes
    EXPECT_GT(e.air_brake, 0.8 * -e.kinetic) << v;
    EXPECT_LT(std::abs(e.balance_residual), 1e-3 * e.LargestComponent()) << v;
    delay[k] = r.summary.max_brake_delay_s;
    dist[k] = r.summary.stopping_distance_m;
    EXPECT_GT(dist[k], 300.0) << v;
    ++k;
  }
  EXPECT_LT(delay[1], delay[0]);  // DP signals from the middle
  EXPECT_LT(delay[2], delay[1]);  // and an EOT device from the rear
  EXPECT_LE(dist[1], dist[0]);
  EXPECT_LE(dist[2], dist[1]);
}

}  // namespace
}  // namespace haulsim
