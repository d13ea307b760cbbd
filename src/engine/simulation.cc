#include "engine/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "engine/units.h"

namespace haulsim {

double EnergyLedger::LargestComponent() const {
  double m = 0.0;
  for (double e : {traction, dynamic_brake, propulsion_resistance, curving_resistance, air_brake, gravitational,
                   kinetic, draft_gear, draft_gear_stored})
    m = std::max(m, std::abs(e));
  return m;
}

const char* TripStatusName(TripStatus s) {
  switch (s) {
    case TripStatus::kCompleted: return "completed";
    case TripStatus::kStopped: return "stopped";
    case TripStatus::kTimeLimit: return "time_limit";
    case TripStatus::kDiverged: return "diverged";
  }
  return "?";
}

Workspace::Workspace(const TrainModel& m) {
  const std::size_t n = m.n_vehicles(), c = m.n_connections();
  for (auto* a : {&force_N, &accel_mps2, &drive_N, &hold_N, &brake_pressure_Pa, &x1, &v1, &k1x, &k1v, &k2x, &k2v, &k3x, &k3v, &k4x,
                  &k4v, &tri_a, &tri_b, &tri_r, &tri_cp})
    a->assign(n, 0.0);
  for (auto* a : {&delta_m, &delta_rate_mps, &coupler_N, &K_N_per_m, &C_Ns_per_m}) a->assign(c, 0.0);
  route_hint.assign(n, 0);
}

TrainState InitialState(const TrainModel& m) {
  TrainState s;
  const std::size_t n = m.n_vehicles();
  s.x.resize(n);
  s.v = m.initial.speed_mps;
  s.stuck.assign(n, 0);
  s.brake.cylinders.assign(n, CylinderState{});
  s.brake.independent.assign(n, BrakePhase{});
  s.x[0] = m.initial.front_position_m - 0.5 * m.length_m[0];
  for (std::size_t i = 0; i + 1 < n; ++i) {
    double delta = 0.0;
    const DraftGearParams& g = m.connections[i];
    if (m.initial.couplers == CouplerStart::kStretched) delta = g.draft.slack_m;
    if (m.initial.couplers == CouplerStart::kBunched) delta = -g.buff.slack_m;
    s.x[i + 1] = s.x[i] - m.spacing_m[i] - delta;
  }
  return s;
}

void EvaluateForces(const TrainModel& m, const TrainState& s, const double* x, const double* v, double t,
                    Workspace& ws, bool jacobian) {
  const Controls& c = s.controls;
  const std::uint8_t* stuck = s.stuck.data();
  const bool air = m.air_brake.enabled;
  const std::size_t n = m.n_vehicles();
  const std::size_t nc = m.n_connections();
  PowerTerms p;
  // connections: Eq. (1), delta_i = x_i - x_{i+1} - spacing_i, +F pulls i back and i+1 forward
  for (std::size_t i = 0; i < nc; ++i) {
    const double delta = x[i] - x[i + 1] - m.spacing_m[i];
    const double rate = v[i] - v[i + 1];
    const ConnectionForce f = EvaluateConnection(m.connections[i], delta, rate);
    ws.delta_m[i] = delta;
    ws.delta_rate_mps[i] = rate;
    ws.coupler_N[i] = f.F_N;
    if (jacobian) {
      ws.K_N_per_m[i] = std::max(f.dF_ddelta, 0.0);
      ws.C_Ns_per_m[i] = std::max(f.dF_dvelocity, 0.0);
    }
    const double pw = f.F_N * rate;
    p.gear += pw;
    if (pw > 0.0) p.gear_loading += pw;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double mass = m.mass_kg[i];
    const double vi = v[i];
    const double speed = std::abs(vi);
    // couplers and gravity
    double drive = (i > 0 ? ws.coupler_N[i - 1] : 0.0) - (i < nc ? ws.coupler_N[i] : 0.0);
    const std::size_t seg = m.route.Segment(x[i], ws.route_hint[i]);
    drive += GravityForce(mass, m.route.GradeIn(seg, x[i]));
    // traction and dynamic brake (forward travel is +x; DB opposes motion)
    const int l = m.loco_index[i];
    if (l >= 0) {
      const LocomotiveParams& lp = m.locos[l];
      const double Ft = TractiveForce(lp, mass, c.traction, vi);
      const double Fdb = DynamicBrakeForce(lp, mass, c.dynamic_brake, vi);
      const double dir = vi >= 0.0 ? 1.0 : -1.0;
      drive += Ft * dir - Fdb * dir;
      p.traction += Ft * speed;
      p.dynamic_brake += Fdb * speed;
    }
    // air brake: cylinder pressure from the fitted model, Eqs. (2)-(6); locomotives
    // take the larger of the automatic and the independent brake
    double p_cyl = 0.0;
    if (air) {
      p_cyl = CylinderPressure(m.air_brake.curves, s.brake.cylinders[i], t);
      if (l >= 0) p_cyl = std::max(p_cyl, PhasePressure(m.air_brake.curves, s.brake.independent[i], t));
    }
    ws.brake_pressure_Pa[i] = p_cyl;
    const double Fab = BrakeForce(m.rigging[i], p_cyl, vi);
    // resistances and brakes oppose motion; at rest they hold up to the starting
    // resistance plus the brake force
    const double radius = m.route.CurveRadiusIn(seg, x[i]);
    const double Rp = PropulsionResistance(m.davis[i], mass, vi);
    const double Rc = CurvingResistance(mass, radius);
    ws.drive_N[i] = drive;
    ws.hold_N[i] = m.starting_resistance_ratio[i] * mass * units::kGravity_mps2 + Rc + Fab;
    double F;
    if (stuck[i]) {
      F = 0.0;
    } else {
      const double dir = vi > 0.0 ? 1.0 : (vi < 0.0 ? -1.0 : (drive > 0.0 ? 1.0 : -1.0));
      F = drive - dir * (Rp + Rc + Fab);
      p.propulsion += Rp * speed;
      p.curving += Rc * speed;
      p.air_brake += Fab * speed;
    }
    ws.force_N[i] = F;
    ws.accel_mps2[i] = F / m.inertia_kg[i];
  }
  ws.power = p;
}

double StoredGearEnergy(const TrainModel& m, const std::vector<double>& x) {
  double E = 0.0;
  for (std::size_t i = 0; i < m.n_connections(); ++i)
    E += StoredEnergy(m.connections[i], x[i] - x[i + 1] - m.spacing_m[i]);
  return E;
}

double KineticEnergy(const TrainModel& m, const std::vector<double>& v) {
  // Eq. (8) of [Wu2014] (with the rotating-mass allowance in the inertia).
  double E = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) E += 0.5 * m.inertia_kg[i] * v[i] * v[i];
  return E;
}

double PotentialEnergy(const TrainModel& m, const std::vector<double>& x) {
  double E = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) E += m.mass_kg[i] * units::kGravity_mps2 * m.route.Elevation(x[i]);
  return E;
}

namespace {

// Stick test for vehicles at rest (docs/model.md, stick/slip): a vehicle at rest stays at
// rest while the net driving force is within what its starting resistance holds.
// Vehicles whose velocity crossed zero in the last step and that would be held are
// brought to rest; their remaining kinetic energy was taken by the resistance.
// Returns true when any velocity changed (forces must be re-evaluated).
bool UpdateStick(const TrainModel& m, TrainState& s, const Workspace& ws, const std::vector<double>& v_prev) {
  bool changed = false;
  for (std::size_t i = 0; i < s.v.size(); ++i) {
    const bool held = std::abs(ws.drive_N[i]) <= ws.hold_N[i];
    if (s.stuck[i]) {
      if (!held) s.stuck[i] = 0;
      continue;
    }
    const bool crossed = s.v[i] == 0.0 || v_prev[i] * s.v[i] < 0.0;
    if (crossed && held) {
      if (s.v[i] != 0.0) {
        s.work.propulsion += 0.5 * m.inertia_kg[i] * s.v[i] * s.v[i];
        s.v[i] = 0.0;
        changed = true;
      }
      s.stuck[i] = 1;
      ++s.stick_events;
    }
  }
  return changed;
}

// The train counts as stopped when no vehicle moves faster than 1 cm/s. (Exact rest
// is not always reached: a smooth friction law has no static band, so a compressed
// gear at standstill can keep creeping very slowly while it unloads.)
bool AllAtRest(const TrainState& s) {
  for (double v : s.v)
    if (std::abs(v) > 0.01) return false;
  return true;
}

}  // namespace

TripResult RunTrip(const TrainModel& m, TripObserver* observer) {
  TripResult r;
  const std::size_t n = m.n_vehicles(), nc = m.n_connections();
  TrainState s = InitialState(m);
  Workspace ws(m);
  const SolverOptions& so = m.solver;
  const bool adaptive = so.adaptive && so.scheme == IntegrationScheme::kRosenbrock2;
  const double h_max = so.step_s;
  const double out_dt = so.output_interval_s, ctl_dt = m.driving.driver.control_interval_s;
  // events the steps land on exactly: samples, driver actions, schedule keys, the end
  std::int64_t k_out = 0, k_ctl = 0;
  const bool time_schedule =
      m.driving.mode == DrivingMode::kSchedule && m.driving.schedule.axis() == ScheduleAxis::kTime;
  auto next_event = [&](double t) {
    double e = std::min(static_cast<double>(k_out) * out_dt, so.max_time_s);
    // every mode lands on the driver's control grid, so a recorded run replayed as a
    // schedule takes exactly the same steps
    e = std::min(e, static_cast<double>(k_ctl) * ctl_dt);
    if (time_schedule) {
      const auto& keys = m.driving.schedule.keys();
      auto it = std::upper_bound(keys.begin(), keys.end(), t + 1e-12);
      if (it != keys.end()) e = std::min(e, *it);
    }
    return e;
  };
  const double t_eps = 1e-9 * h_max;
  double h_try = adaptive ? 0.1 * h_max : h_max;  // next step length the controller proposes
  double last_h = h_max;
  double last_t = 0.0;

  Envelopes& env = r.envelopes;
  env.max_force_N.assign(nc, -INFINITY);
  env.min_force_N.assign(nc, INFINITY);
  env.max_deflection_m.assign(nc, -INFINITY);
  env.min_deflection_m.assign(nc, INFINITY);
  env.max_abs_acceleration_mps2.assign(n, 0.0);
  TripSummary& sum = r.summary;

  const double KE0 = KineticEnergy(m, s.v);
  const double PE0 = PotentialEnergy(m, s.x);
  const double U0 = StoredGearEnergy(m, s.x);
  const double front0 = s.x[0];
  auto wall_last = std::chrono::steady_clock::now();

  // Stick/slip is decided per step: a vehicle held at the start of a step is pinned
  // for the whole step. If the forces at the end of the step would have broken it
  // away, the step is redone with the vehicle free, so no impulse is lost (the
  // two-wagon impact conserves momentum to round-off).
  TrainState prev;
  bool have_prev = false;
  std::vector<double> prev_force(nc, 0.0);  // coupler forces at the previous step
  for (;;) {
    if (have_prev) {
      for (int redo = 0;; ++redo) {
        EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
        bool broke = false;
        for (std::size_t i = 0; i < n; ++i) {
          if (s.stuck[i] && std::abs(ws.drive_N[i]) > ws.hold_N[i]) {
            prev.stuck[i] = 0;
            broke = true;
          }
        }
        if (!broke || redo > static_cast<int>(n)) break;
        s = prev;
        EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
        Step(m, s, ws, last_h);
        ++s.step;
        s.t_s = last_t;
      }
    } else {
      EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
    }
    // vehicles coming to rest are held by their starting resistance
    const bool clamped = UpdateStick(m, s, ws, have_prev ? prev.v : s.v);
    // controls for this step
    const Controls before = s.controls;
    const bool act = s.t_s >= static_cast<double>(k_ctl) * ctl_dt - t_eps;
    if (act) ++k_ctl;
    if (m.driving.mode == DrivingMode::kSchedule || (m.driving.mode == DrivingMode::kAuto && act)) {
      switch (m.driving.mode) {
        case DrivingMode::kNone: s.controls = Controls{}; break;
        case DrivingMode::kSchedule: {
          const ControlSchedule& sch = m.driving.schedule;
          const double key = sch.axis() == ScheduleAxis::kTime ? s.t_s : s.x[0] + 0.5 * m.length_m[0];
          s.controls = sch.At(key);
          break;
        }
        case DrivingMode::kAuto: s.controls = AutoDrive(m, s.x.data(), s.v.data(), s.t_s, s.driver); break;
      }
    }
    // a new brake-valve command starts its wave along the train, Eqs. (2)-(6)
    if (m.air_brake.enabled && !(s.controls.brake == s.brake.command)) {
      const bool was_applied = s.brake.in_emergency || s.brake.applied_reduction_Pa > 0.0;
      s.brake.last_wave_applied = false;
      ApplyBrakeCommand(m.air_brake, m.brake_position_m, s.controls.brake, s.t_s, s.brake);
      if (s.brake.last_wave_applied) {
        ++sum.brake_applications;
        if (sum.first_brake_time_s < 0.0) sum.first_brake_time_s = s.t_s;
        if (!was_applied) {  // a new application, not a graduation
          sum.last_application_time_s = s.t_s;
          sum.last_application_position_m = s.x[0] + 0.5 * m.length_m[0];
        }
        for (const CylinderState& c : s.brake.cylinders) sum.max_brake_delay_s = std::max(sum.max_brake_delay_s, c.delay_s);
      }
    }
    if (clamped || !(s.controls == before))
      EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
    r.controls.Append(s.t_s, s.controls);

    // divergence guards
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.v[i]) || !std::isfinite(ws.accel_mps2[i]) ||
          std::abs(ws.accel_mps2[i]) > m.solver.max_abs_acceleration_mps2) {
        std::ostringstream os;
        os << "diverged at t = " << s.t_s << " s: vehicle " << i << " acceleration " << ws.accel_mps2[i]
           << " m/s^2 (limit solver.max_abs_acceleration_mps2 = " << m.solver.max_abs_acceleration_mps2
           << "); reduce solver.step_s";
        r.status = TripStatus::kDiverged;
        r.message = os.str();
        break;
      }
    }
    for (std::size_t i = 0; i < nc && r.status != TripStatus::kDiverged; ++i) {
      if (!std::isfinite(ws.coupler_N[i]) || std::abs(ws.coupler_N[i]) > m.solver.max_abs_force_N) {
        std::ostringstream os;
        os << "diverged at t = " << s.t_s << " s: connection " << i << " force " << ws.coupler_N[i]
           << " N (limit solver.max_abs_force_kN = " << m.solver.max_abs_force_N / 1000.0 << ")";
        r.status = TripStatus::kDiverged;
        r.message = os.str();
      }
    }
    if (r.status == TripStatus::kDiverged) break;

    // envelopes and extremes; a connection that turned round within the last step
    // (d(delta)/dt changed sign) has its force peak between the step points, which is
    // found on the cubic Hermite interpolant of delta over the step
    auto record = [&](std::size_t i, double F, double d, double pos, double t) {
      env.max_force_N[i] = std::max(env.max_force_N[i], F);
      env.min_force_N[i] = std::min(env.min_force_N[i], F);
      env.max_deflection_m[i] = std::max(env.max_deflection_m[i], d);
      env.min_deflection_m[i] = std::min(env.min_deflection_m[i], d);
      if (F > sum.max_draft_force_N) {
        sum.max_draft_force_N = F;
        sum.max_draft_connection = static_cast<int>(i);
        sum.max_draft_position_m = pos;
        sum.max_draft_time_s = t;
      }
      if (-F > sum.max_buff_force_N) {
        sum.max_buff_force_N = -F;
        sum.max_buff_connection = static_cast<int>(i);
        sum.max_buff_position_m = pos;
        sum.max_buff_time_s = t;
      }
    };
    for (std::size_t i = 0; i < nc && have_prev; ++i) {
      const double r0 = prev.v[i] - prev.v[i + 1], r1 = ws.delta_rate_mps[i];
      if (!(r0 * r1 < 0.0)) continue;
      // only where the step could hold a new extreme of this connection
      const double F0 = prev_force[i], F1 = ws.coupler_N[i];
      const double dF = std::abs(F1 - F0) + 0.1 * std::max(std::abs(F0), std::abs(F1)) + 1.0;
      if (std::max(F0, F1) + dF < env.max_force_N[i] && std::min(F0, F1) - dF > env.min_force_N[i]) continue;
      const double d0 = prev.x[i] - prev.x[i + 1] - m.spacing_m[i], d1 = ws.delta_m[i];
      const double h = last_h;
      for (int k = 1; k < 16; ++k) {
        const double u = k / 16.0;
        const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
        const double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
        const double d = h00 * d0 + h10 * h * r0 + h01 * d1 + h11 * h * r1;
        const double rate = ((6 * u * u - 6 * u) * d0 + (3 * u * u - 4 * u + 1) * h * r0 +
                             (-6 * u * u + 6 * u) * d1 + (3 * u * u - 2 * u) * h * r1) / h;
        const double F = EvaluateConnection(m.connections[i], d, rate).F_N;
        record(i, F, d, 0.5 * (s.x[i] + s.x[i + 1]), s.t_s - (1.0 - u) * h);
      }
    }
    for (std::size_t i = 0; i < nc; ++i) {
      const double F = ws.coupler_N[i], d = ws.delta_m[i];
      record(i, F, d, 0.5 * (s.x[i] + s.x[i + 1]), s.t_s);
      prev_force[i] = F;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double a = std::abs(ws.accel_mps2[i]);
      env.max_abs_acceleration_mps2[i] = std::max(env.max_abs_acceleration_mps2[i], a);
      if (a > sum.max_abs_acceleration_mps2) {
        sum.max_abs_acceleration_mps2 = a;
        sum.max_acceleration_vehicle = static_cast<int>(i);
      }
      sum.max_speed_mps = std::max(sum.max_speed_mps, std::abs(s.v[i]));
      sum.max_cylinder_pressure_Pa = std::max(sum.max_cylinder_pressure_Pa, ws.brake_pressure_Pa[i]);
      const double limit = m.route.SpeedLimitIn(m.route.Segment(s.x[i], ws.route_hint[i]));
      sum.max_overspeed_mps = std::max(sum.max_overspeed_mps, std::abs(s.v[i]) - limit);
    }

    if (s.t_s >= static_cast<double>(k_out) * out_dt - t_eps) {
      ++k_out;
      if (observer) observer->OnSample(m, s, ws);
    }

    // end conditions
    const double front = s.x[0] + 0.5 * m.length_m[0];
    if (front >= m.route.end_m()) {
      r.status = TripStatus::kCompleted;
      r.message = "lead reached the end of the route";
      break;
    }
    if (m.driving.mode == DrivingMode::kAuto && s.driver.stopping && AllAtRest(s)) {
      r.status = TripStatus::kStopped;
      r.message = "train stopped at the end of the route";
      break;
    }
    // a schedule ends when the train, having moved, has come to rest with no traction
    // after its last key (a replayed recording therefore ends where the run stopped);
    // a train that never moves (a brake rig) runs to solver.max_time_s
    const bool past_last_key =
        m.driving.mode == DrivingMode::kSchedule &&
        (time_schedule ? s.t_s >= m.driving.schedule.keys().back() : front >= m.driving.schedule.keys().back());
    if (past_last_key && sum.max_speed_mps > 0.1 && s.controls.traction == 0.0 && AllAtRest(s)) {
      r.status = TripStatus::kStopped;
      r.message = "train at rest after the last schedule entry";
      break;
    }
    if (s.t_s >= so.max_time_s - t_eps) {
      r.status = TripStatus::kTimeLimit;
      r.message = "reached solver.max_time_s";
      break;
    }
    if (observer) {
      const auto now = std::chrono::steady_clock::now();
      if (now - wall_last > std::chrono::seconds(1)) {
        wall_last = now;
        const double by_route = (front - m.initial.front_position_m) /
                                std::max(1.0, m.route.end_m() - m.initial.front_position_m);
        const double by_time = s.t_s / m.solver.max_time_s;
        observer->OnProgress(std::clamp(std::max(by_route, by_time), 0.0, 1.0), s);
      }
    }

    // advance: one step (adaptive: repeated with a shorter step until its local error
    // is within tolerance), landing exactly on the next event
    prev = s;
    have_prev = true;
    const double t_next = next_event(s.t_s);
    for (;;) {
      double h = std::min(h_try, h_max);
      bool lands = false;
      if (s.t_s + h >= t_next - t_eps) {
        h = t_next - s.t_s;
        lands = true;
      }
      const double err = Step(m, s, ws, h);
      if (adaptive && err > 1.0 && h > so.min_step_s) {
        // reject: restore and retry with a shorter step (order-2 controller)
        h_try = std::max(so.min_step_s, h * std::max(0.2, 0.9 / std::sqrt(err)));
        s = prev;
        EvaluateForces(m, s, s.x.data(), s.v.data(), s.t_s, ws, true);
        continue;
      }
      if (adaptive) {
        const double grow = err > 0.0 ? std::min(2.0, 0.9 / std::sqrt(err)) : 2.0;
        if (!lands || grow < 1.0) h_try = std::max(so.min_step_s, h * grow);
      }
      last_h = h;
      last_t = lands ? t_next : s.t_s + h;
      s.t_s = last_t;
      ++s.step;
      break;
    }
  }
  // final sample so histories end at the last state
  if (observer && r.status != TripStatus::kDiverged && s.t_s > static_cast<double>(k_out - 1) * out_dt + t_eps)
    observer->OnSample(m, s, ws);

  r.final_brake = s.brake;
  sum.trip_time_s = s.t_s;
  sum.distance_m = s.x[0] - front0;
  if (r.status == TripStatus::kStopped && sum.last_application_time_s >= 0.0)
    sum.stopping_distance_m = s.x[0] + 0.5 * m.length_m[0] - sum.last_application_position_m;
  sum.steps = s.step;
  for (std::size_t i = 0; i < nc; ++i) {
    if (!std::isfinite(env.max_force_N[i])) env.max_force_N[i] = env.min_force_N[i] = 0.0;
    if (!std::isfinite(env.max_deflection_m[i])) env.max_deflection_m[i] = env.min_deflection_m[i] = 0.0;
  }

  // energy ledger, Eqs. (7)-(9)
  EnergyLedger& E = r.energy;
  const WorkIntegrals& w = s.work;
  E.traction = w.traction;
  E.dynamic_brake = w.dynamic_brake;
  E.propulsion_resistance = w.propulsion;
  E.curving_resistance = w.curving;
  E.air_brake = w.air_brake;
  E.gravitational = PotentialEnergy(m, s.x) - PE0;
  E.kinetic = KineticEnergy(m, s.v) - KE0;
  E.draft_gear_stored = StoredGearEnergy(m, s.x) - U0;
  E.draft_gear = w.gear - E.draft_gear_stored;
  E.balance_residual = E.traction - (E.dynamic_brake + E.propulsion_resistance + E.curving_resistance +
                                     E.air_brake + E.gravitational + E.kinetic + E.draft_gear +
                                     E.draft_gear_stored);
  return r;
}

}  // namespace haulsim
