// A workspace passed to RunTrip by the caller (reused across trips and models) must
// give exactly the results of a fresh one: same summary, energy ledger, envelopes,
// controls and samples, compared with ==.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "validation/test_models.h"

namespace haulsim {
namespace {

using testing::ImpactModel;
using testing::Recorder;

// A locomotive and 20 wagons starting from rest on a route with grades, a curve and
// speed-limit changes: traction, then a service application to a stop. Covers
// breakaway, brake waves, adaptive steps and the route hints.
TrainModel BrakingTrain() {
  VehicleType loco = testing::Wagon(100e3);
  loco.name = "loco";
  loco.kind = VehicleKind::kLocomotive;
  loco.loco.traction = ForceEnvelope{380e3, 4.8e6, 0.0, {}};
  loco.loco.dynamic_brake = ForceEnvelope{230e3, 4.79e6, units::KmhToMps(10.0), {}};
  std::vector<std::uint16_t> seq = {0};
  seq.insert(seq.end(), 20, 1);
  const double k = 1.0 / 3.6;
  Route route({RoutePoint{0, 0, 0, 80 * k}, RoutePoint{400, 0, 0, 80 * k}, RoutePoint{700, -3, 600, 60 * k},
               RoutePoint{1000, -6, 0, 60 * k}, RoutePoint{1300, -3, 0, 70 * k}, RoutePoint{6000, -3, 0, 70 * k}});
  TrainModel m = AssembleTrain({loco, testing::Wagon(100e3)}, seq, std::vector<DraftGearParams>(seq.size() - 1),
                               std::move(route));
  m.initial.front_position_m = m.train_length_m() + 50.0;
  m.initial.speed_mps.assign(m.n_vehicles(), 0.0);
  Controls power, brake;
  power.traction = 0.6;
  brake.brake.reduction_Pa = 100e3;
  m.driving.mode = DrivingMode::kSchedule;
  m.driving.schedule = ControlSchedule(ScheduleAxis::kTime, {0.0, 90.0}, {power, brake});
  m.solver.output_interval_s = 1.0;
  m.solver.max_time_s = 400.0;
  Validate(m);
  return m;
}

// A longer train (60 wagons) rolling on a route of many short segments: a workspace
// used on it first holds more vehicles and larger route hints than BrakingTrain's.
TrainModel LongTrain() {
  std::vector<RoutePoint> pts;
  for (int i = 0; i <= 100; ++i) pts.push_back(RoutePoint{50.0 * i, (i % 2) * 0.5, 0.0, 25.0});
  TrainModel m = AssembleTrain({testing::Wagon(80e3)}, std::vector<std::uint16_t>(60, 0),
                               std::vector<DraftGearParams>(59), Route(std::move(pts)));
  m.initial.front_position_m = 4900.0;
  m.initial.speed_mps.assign(m.n_vehicles(), 5.0);
  m.driving.mode = DrivingMode::kNone;
  m.solver.output_interval_s = 0.5;
  m.solver.max_time_s = 5.0;
  Validate(m);
  return m;
}

void ExpectSameResult(const TripResult& a, const TripResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  const TripSummary &s = a.summary, &t = b.summary;
  EXPECT_EQ(s.trip_time_s, t.trip_time_s);
  EXPECT_EQ(s.distance_m, t.distance_m);
  EXPECT_EQ(s.max_draft_force_N, t.max_draft_force_N);
  EXPECT_EQ(s.max_draft_connection, t.max_draft_connection);
  EXPECT_EQ(s.max_draft_position_m, t.max_draft_position_m);
  EXPECT_EQ(s.max_draft_time_s, t.max_draft_time_s);
  EXPECT_EQ(s.max_buff_force_N, t.max_buff_force_N);
  EXPECT_EQ(s.max_buff_connection, t.max_buff_connection);
  EXPECT_EQ(s.max_buff_position_m, t.max_buff_position_m);
  EXPECT_EQ(s.max_buff_time_s, t.max_buff_time_s);
  EXPECT_EQ(s.max_abs_acceleration_mps2, t.max_abs_acceleration_mps2);
  EXPECT_EQ(s.max_acceleration_vehicle, t.max_acceleration_vehicle);
  EXPECT_EQ(s.max_speed_mps, t.max_speed_mps);
  EXPECT_EQ(s.max_overspeed_mps, t.max_overspeed_mps);
  EXPECT_EQ(s.steps, t.steps);
  EXPECT_EQ(s.first_brake_time_s, t.first_brake_time_s);
  EXPECT_EQ(s.last_application_time_s, t.last_application_time_s);
  EXPECT_EQ(s.last_application_position_m, t.last_application_position_m);
  EXPECT_EQ(s.stopping_distance_m, t.stopping_distance_m);
  EXPECT_EQ(s.max_brake_delay_s, t.max_brake_delay_s);
  EXPECT_EQ(s.max_cylinder_pressure_Pa, t.max_cylinder_pressure_Pa);
  EXPECT_EQ(s.brake_applications, t.brake_applications);
  const EnergyLedger &e = a.energy, &f = b.energy;
  EXPECT_EQ(e.traction, f.traction);
  EXPECT_EQ(e.dynamic_brake, f.dynamic_brake);
  EXPECT_EQ(e.propulsion_resistance, f.propulsion_resistance);
  EXPECT_EQ(e.curving_resistance, f.curving_resistance);
  EXPECT_EQ(e.air_brake, f.air_brake);
  EXPECT_EQ(e.gravitational, f.gravitational);
  EXPECT_EQ(e.kinetic, f.kinetic);
  EXPECT_EQ(e.draft_gear, f.draft_gear);
  EXPECT_EQ(e.draft_gear_stored, f.draft_gear_stored);
  EXPECT_EQ(e.balance_residual, f.balance_residual);
  EXPECT_EQ(a.envelopes.max_force_N, b.envelopes.max_force_N);
  EXPECT_EQ(a.envelopes.min_force_N, b.envelopes.min_force_N);
  EXPECT_EQ(a.envelopes.max_deflection_m, b.envelopes.max_deflection_m);
  EXPECT_EQ(a.envelopes.min_deflection_m, b.envelopes.min_deflection_m);
  EXPECT_EQ(a.envelopes.max_abs_acceleration_mps2, b.envelopes.max_abs_acceleration_mps2);
  EXPECT_EQ(a.controls.time_s, b.controls.time_s);
  EXPECT_TRUE(a.controls.controls == b.controls.controls);
}

void ExpectSameSamples(const Recorder& a, const Recorder& b) {
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.a, b.a);
  EXPECT_EQ(a.F, b.F);
  EXPECT_EQ(a.p, b.p);
}

TEST(Workspace, ResizeFitsTheModelAndClearsRouteHints) {
  const TrainModel big = LongTrain(), small = BrakingTrain();
  Workspace ws;
  RunTrip(big, ws);
  bool moved_hint = false;
  for (std::size_t h : ws.route_hint) moved_hint = moved_hint || h > 0;
  EXPECT_TRUE(moved_hint);  // the first trip left hints behind
  ws.Resize(small);
  EXPECT_EQ(ws.force_N.size(), small.n_vehicles());
  EXPECT_EQ(ws.tri.back.size(), small.n_vehicles());
  EXPECT_EQ(ws.coupler_N.size(), small.n_connections());
  EXPECT_EQ(ws.route_hint, std::vector<std::size_t>(small.n_vehicles(), 0));
}

TEST(Workspace, ReusedWorkspaceGivesTheResultsOfAFreshOne) {
  const TrainModel m = BrakingTrain();
  Recorder fresh_rec;
  const TripResult fresh = RunTrip(m, &fresh_rec);
  // the trip does what the model promises: it moves, brakes and stops
  ASSERT_EQ(fresh.status, TripStatus::kStopped) << fresh.message;
  ASSERT_GT(fresh.summary.brake_applications, 0);
  ASSERT_GT(fresh.summary.max_speed_mps, 1.0);

  // a workspace first sized for a larger and for a smaller model, then run twice on m
  for (const TrainModel& other : {LongTrain(), ImpactModel(1.0, DraftGearParams{})}) {
    ASSERT_NE(other.n_vehicles(), m.n_vehicles());
    Workspace ws(other);
    const TripResult o = RunTrip(other, ws);
    ASSERT_NE(o.status, TripStatus::kDiverged) << o.message;
    for (int pass = 0; pass < 2; ++pass) {
      SCOPED_TRACE("other model of " + std::to_string(other.n_vehicles()) + " vehicles, pass " +
                   std::to_string(pass));
      Recorder rec;
      const TripResult r = RunTrip(m, ws, &rec);
      ExpectSameResult(r, fresh);
      ExpectSameSamples(rec, fresh_rec);
    }
  }
}

}  // namespace
}  // namespace haulsim
