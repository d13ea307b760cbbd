// Small models built in code for the physics validation tests.
#pragma once

#include <cmath>
#include <vector>

#include "engine/simulation.h"
#include "engine/units.h"

namespace haulsim::testing {

inline Route LevelRoute(double length_m, double grade = 0.0, double limit_kmh = 100.0) {
  return Route({RoutePoint{0.0, 0.0, 0.0, units::KmhToMps(limit_kmh)},
                RoutePoint{length_m, grade * length_m, 0.0, units::KmhToMps(limit_kmh)}});
}

inline VehicleType Wagon(double mass_kg, bool resistance = true) {
  VehicleType t;
  t.name = "wagon";
  t.mass_kg = mass_kg;
  t.length_m = 14.0;
  if (!resistance) {
    t.davis = DavisCoefficients{0.0, 0.0, 0.0};
    t.starting_resistance_ratio = 0.0;
  }
  return t;
}

// A 138 t locomotive with 500 kN of traction and 400 kN of dynamic brake (9.6 MW
// each, the brake fading below 1 m/s): enough to run a train's slack out and in.
inline VehicleType SlackTestLocomotive() {
  VehicleType loco = Wagon(138e3);
  loco.name = "loco";
  loco.kind = VehicleKind::kLocomotive;
  loco.length_m = 20.0;
  loco.loco.traction.max_force_N = 500e3;
  loco.loco.traction.max_power_W = 9.6e6;
  loco.loco.dynamic_brake.max_force_N = 400e3;
  loco.loco.dynamic_brake.max_power_W = 9.6e6;
  loco.loco.dynamic_brake.fade_speed_mps = 1.0;
  return loco;
}

// Two wagons, vehicle 1 striking the standing vehicle 0 at v0 (buff impact).
inline TrainModel ImpactModel(double v0_mps, const DraftGearParams& gear, double mass_kg = 93e3,
                              bool resistance = false, double step_s = 2.5e-4) {
  TrainModel m = AssembleTrain({Wagon(mass_kg, resistance)}, {0, 0}, {gear}, LevelRoute(500.0));
  m.initial.front_position_m = 200.0;
  m.initial.speed_mps = {0.0, v0_mps};
  m.driving.mode = DrivingMode::kNone;
  m.solver.step_s = step_s;
  m.solver.adaptive = false;  // fixed steps unless a test asks for adaptive control
  m.solver.output_interval_s = step_s;
  m.solver.max_time_s = 1.5;
  Validate(m);
  return m;
}

// A linear spring, no slack, no friction, no preload: F = k delta on both sides.
inline DraftGearParams LinearSpring(double k_N_per_m) {
  DraftGearParams g;
  for (GearSide* s : {&g.draft, &g.buff}) {
    s->slack_m = 0.0;
    s->preload_N = 0.0;
    s->engagement_m = 1e-12;
    s->travel_m = 1.0;
    s->spring_force_full_N = k_N_per_m * (s->travel_m - s->engagement_m);
    s->spring_exponent = 1.0;
    s->mu_static = s->mu_kinetic = 0.0;
  }
  return g;
}

// Records every sample of a run.
struct Recorder : TripObserver {
  std::vector<double> t, momentum, min_force, max_force;
  std::vector<std::vector<double>> x, v, a, F, delta, p;
  void OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) override {
    t.push_back(s.t_s);
    double mv = 0.0;
    for (std::size_t i = 0; i < s.v.size(); ++i) mv += m.inertia_kg[i] * s.v[i];
    momentum.push_back(mv);
    x.push_back(s.x);
    v.push_back(s.v);
    a.push_back(ws.accel_mps2);
    F.push_back(ws.coupler_N);
    delta.push_back(ws.delta_m);
    p.push_back(ws.brake_pressure_Pa);
  }
};

}  // namespace haulsim::testing
