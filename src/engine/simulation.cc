#include "engine/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "engine/connection_kernel.h"
#include "engine/exp.h"
#include "engine/forces.h"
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

Workspace::Workspace(const TrainModel& m) { Resize(m); }

void Workspace::Resize(const TrainModel& m) {
  const std::size_t n = m.n_vehicles(), c = m.n_connections();
  for (auto* a : {&force_N, &accel_mps2, &drive_N, &hold_N, &brake_pressure_Pa, &curving_ratio, &propulsion_W, &curving_W, &air_brake_W, &x1, &v1, &k1x, &k1v, &k2x, &k2v, &k3x, &k3v,
                  &force_start_N, &tri_r, &chain_terms})
    a->assign(n, 0.0);
  tri.Resize(n);
  for (auto* a : {&delta_m, &delta_rate_mps, &coupler_N, &K_N_per_m, &C_Ns_per_m, &friction_decay, &error_flags}) a->assign(c, 0.0);
  // route hints index the previous model's route: a stale one must not carry over
  route_hint.assign(n, 0);
  turned_index.assign(c, 0);
  power = power_start = PowerTerms{};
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
  const double* spacing = m.spacing_m.data();
  double* delta = ws.delta_m.data();
  double* rate = ws.delta_rate_mps.data();
  double* coupler = ws.coupler_N.data();
  double* K = ws.K_N_per_m.data();
  double* C = ws.C_Ns_per_m.data();
  PowerTerms p;
  // connections: Eq. (1), delta_i = x_i - x_{i+1} - spacing_i, +F pulls i back and i+1 forward
  Loops().differences(nc, x, v, spacing, delta, rate);
  EvaluateConnectionBatch(m.connection_batch, m.connection_constants.data(), m.connections.data(), delta, rate,
                          ws.friction_decay.data(), coupler, jacobian ? K : nullptr, jacobian ? C : nullptr);
  if (jacobian) {
    for (std::size_t i = 0; i < nc; ++i) {
      K[i] = std::max(K[i], 0.0);
      C[i] = std::max(C[i], 0.0);
    }
  }
  for (std::size_t i = 0; i < nc; ++i) {
    const double pw = coupler[i] * rate[i];
    p.gear += pw;
    // without a branch (its outcome follows each connection's loading); adding +0.0
    // leaves the sum as it was, which is never -0.0
    p.gear_loading += pw > 0.0 ? pw : 0.0;
  }
  const VehicleConstants* vc = m.vehicle_constants.data();
  const CylinderState* cylinders = s.brake.cylinders.data();
  const BrakePhase* independent = s.brake.independent.data();
  const BrakeRigging* rigging = m.rigging.data();
  std::size_t* route_hint = ws.route_hint.data();
  double* drive_N = ws.drive_N.data();
  double* hold_N = ws.hold_N.data();
  double* brake_pressure = ws.brake_pressure_Pa.data();
  double* force = ws.force_N.data();
  double* accel = ws.accel_mps2.data();
  double* curving = ws.curving_ratio.data();
  // The vehicles in three passes, each free of the branches of the others (the sums
  // keep their order, so the forces are the same to the bit):
  // 1. couplers and gravity, with the grade and curving ratio of the vehicle's track;
  // 2. the locomotives: traction and dynamic brake. The reverser is set for forward
  //    travel (+x), so traction pushes forwards even on a train rolling back; DB
  //    opposes motion. Locomotives also take the larger of the automatic and the
  //    independent brake;
  // 3. air brake (Eqs. (2)-(6), unless no command ever set a phase), resistances and
  //    the stick/slip hold.
  const Route::TrackTable route = m.route.Tables();
  auto track_pass = [&](std::size_t i) {
    const double xi = x[i];
    const Route::Track& track = route.At(route.Segment(xi, route_hint[i]), xi);
    curving[i] = track.curving_ratio;
    double drive = (i > 0 ? coupler[i - 1] : 0.0) - (i < nc ? coupler[i] : 0.0);
    drive_N[i] = drive + GravityForce(vc[i].resistance, track.grade);
    brake_pressure[i] = 0.0;
  };
  std::size_t rest = 0;  // the vehicles from here on one by one
#if defined(HAULSIM_AVX2_KERNEL)
  if (n > 5 && route.n >= 2 && ConnectionKernelVectorised()) {
    // the interior vehicles four at a time while they stay in their hinted segments;
    // a group with a vehicle that left its segment one by one (that moves the hint)
    static_assert(sizeof(RoutePoint) == kernel::kRoutePointDoubles * sizeof(double) &&
                  sizeof(Route::Track) == kernel::kTrackDoubles * sizeof(double));
    const kernel::TrackPointers tp{&route.points[0].position_m, &route.track[0].grade,
                                   &route.track[0].curving_ratio, route.n};
    track_pass(0);
    rest = 1 + (n - 2) / 4 * 4;
    for (std::size_t i = 1; i < rest;) {
      i = kernel::TrackAvx2(tp, i, rest, x, route_hint, coupler, m.vehicle_batch.minus_weight_N.data(), curving,
                            drive_N, brake_pressure);
      for (const std::size_t end = std::min(i + 4, rest); i < end; ++i) track_pass(i);
    }
  }
#endif
  for (std::size_t i = rest; i < n; ++i) track_pass(i);
  const bool braking = air && !s.brake.idle;
  for (std::size_t l = 0; l < m.loco_vehicle.size(); ++l) {
    const std::size_t i = static_cast<std::size_t>(m.loco_vehicle[l]);
    const double vi = v[i];
    const double mass = vc[i].resistance.mass_kg;
    const LocomotiveParams& lp = m.locos[l];
    const double Ft = TractiveForce(lp, mass, c.traction, vi);
    const double Fdb = DynamicBrakeForce(lp, mass, c.dynamic_brake, vi);
    const double dir = vi >= 0.0 ? 1.0 : -1.0;
    drive_N[i] += Ft - Fdb * dir;
    p.traction += Ft * vi;  // < 0 while rolling back against it
    p.dynamic_brake += Fdb * std::abs(vi);
    if (braking) brake_pressure[i] = PhasePressure(m.air_brake.curves, independent[i], t);
  }
  // the automatic brake's cylinder pressure of vehicle i, or the independent brake's
  // already in brake_pressure[i] where that is larger
  auto cylinder_pressure = [&](std::size_t i) {
    return brake_pressure[i] = std::max(CylinderPressure(m.air_brake.curves, cylinders[i], t), brake_pressure[i]);
  };
  std::size_t done = 0;
#if defined(HAULSIM_AVX2_KERNEL)
  if (ConnectionKernelVectorised()) {
    // four at a time; the powers summed in order here, so the sums are the loop's
    const VehicleBatch& vb = m.vehicle_batch;
    const kernel::VehiclePointers kp{vb.mass_kg.data(), vb.davis_a.data(), vb.davis_b.data(), vb.davis_c.data(),
                                     vb.hold_N.data(),  vb.inv_inertia_per_kg.data()};
    double* pw_p = ws.propulsion_W.data();
    double* pw_c = ws.curving_W.data();
    double* pw_a = ws.air_brake_W.data();
    if (!braking) {
      done = kernel::VehiclesAvx2(kp, n, v, drive_N, curving, stuck, hold_N, force, accel, pw_p, pw_c);
    } else {
      // the cylinder pressures (the phases, Eq. (6)): four at a time where exp is
      // (ExpVectorised), else one by one; then the brake forces with the resistances
      // four at a time
      const std::size_t end = n - n % 4;
      if (ExpVectorised()) {
        const AirBrakeCurves& ac = m.air_brake.curves;
        const kernel::BrakeCurveConstants bc{ac.emergency_first_stage_Pa, ac.emergency_first_stage_time_s,
                                             ac.emergency_first_stage_rate_per_s, kReleaseVentOffset_Pa};
        for (std::size_t i = 0; i < end;) {
          i = kernel::CylinderPressuresAvx2(cylinders, i, end, t, bc, GlibcExpTable(), brake_pressure);
          for (const std::size_t e = std::min(i + 4, end); i < e; ++i) cylinder_pressure(i);
        }
      } else {
        for (std::size_t i = 0; i < end; ++i) cylinder_pressure(i);
      }
      const kernel::BrakePointers kb{vb.piston_area_m2.data(), vb.rigging_ratio.data(), vb.rigging_efficiency.data(),
                                     vb.shoes.data(),          vb.shoe_a.data(),        vb.shoe_p.data(),
                                     vb.shoe_b.data(),         vb.shoe_c.data(),        vb.shoe_d.data(),
                                     vb.shoe_e.data()};
      done = kernel::BrakingVehiclesAvx2(kp, kb, n, v, drive_N, curving, stuck, brake_pressure, hold_N, force, accel,
                                         pw_p, pw_c, pw_a);
    }
    for (std::size_t i = 0; i < done; ++i) {
      p.propulsion += pw_p[i];
      p.curving += pw_c[i];
      if (braking) p.air_brake += pw_a[i];
    }
  }
#endif
  for (std::size_t i = done; i < n; ++i) {
    const VehicleConstants& k = vc[i];
    const double vi = v[i];
    const double speed = std::abs(vi);
    const double drive = drive_N[i];
    double Fab = 0.0;
    if (braking) {
      const double p_cyl = cylinder_pressure(i);
      Fab = p_cyl > 0.0 ? BrakeForce(rigging[i], p_cyl, vi) : 0.0;
    }
    // resistances and brakes oppose motion; at rest they hold up to the starting
    // resistance plus the brake force
    const double Rp = PropulsionResistance(k.resistance, vi);
    const double Rc = curving[i] * k.resistance.mass_kg * units::kGravity_mps2;  // CurvingResistance
    hold_N[i] = k.hold_N + Rc + Fab;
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
    force[i] = F;
    accel[i] = F * k.inv_inertia_per_kg;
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

// Whether any vehicle is held at rest (a loop without branches, which vectorises).
bool AnyHeld(const std::vector<std::uint8_t>& stuck) {
  std::uint8_t held = 0;
  for (const std::uint8_t k : stuck) held |= k;
  return held != 0;
}

// Stick test for vehicles at rest (docs/model.md, stick/slip): a vehicle at rest stays at
// rest while the net driving force is within what its starting resistance holds.
// Vehicles whose velocity crossed zero in the last step, or is below
// solver.rest_speed_mps, and that would be held are brought to rest; their remaining
// kinetic energy was taken by the resistance.
// Returns true when any velocity changed (forces must be re-evaluated).
// Vehicles flagged in `released` broke away at this very instant and are not held
// again by it.
bool UpdateStick(const TrainModel& m, TrainState& s, const Workspace& ws, const std::vector<double>& v_prev,
                 const std::vector<std::uint8_t>& released) {
  // Most steps have no vehicle held and none at rest: then the loop below changes
  // nothing. That is found first without branches (step_loops.h: AtRest).
  if (!AnyHeld(s.stuck) && Loops().at_rest(s.v.size(), s.v.data(), v_prev.data(), m.solver.rest_speed_mps) == 0)
    return false;
  bool changed = false;
  for (std::size_t i = 0; i < s.v.size(); ++i) {
    if (released[i]) continue;
    const bool held = std::abs(ws.drive_N[i]) <= ws.hold_N[i];
    if (s.stuck[i]) {
      if (!held) s.stuck[i] = 0;
      continue;
    }
    // at rest: the velocity crossed zero in the last step, or is inside the rest band
    const bool crossed =
        s.v[i] == 0.0 || v_prev[i] * s.v[i] < 0.0 || std::abs(s.v[i]) < m.solver.rest_speed_mps;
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

namespace {

// The trip loop. Its members are what one pass of the loop hands to the next; each
// pass calls the stages in the order written in Run(), every stage working on s_
// and ws_ in place.
class TripLoop {
 public:
  TripLoop(const TrainModel& m, Workspace& ws, TripObserver* observer);
  TripResult Run();

 private:
  // forces at the current state, with the Jacobian for the Rosenbrock schemes (the
  // only ones that read it: the fixed-step baselines are not charged for it)
  void EvaluateAtState() { EvaluateForces(m_, s_, s_.x.data(), s_.v.data(), s_.t_s, ws_, IsRosenbrock(so_.scheme)); }

  bool StickSlip();
  void SetControls();
  void StartBrakeWaves();
  bool Diverged();
  void SearchPeaks();
  void Record(std::size_t i, double F, double d, double pos, double t);
  void Sample();
  bool Ended();
  void ReportProgress();
  double NextEvent(double t) const;
  void Advance();
  void CountBound(bool landed, double h);
  void Finish();

  const TrainModel& m_;
  Workspace& ws_;
  TripObserver* observer_;
  const SolverOptions& so_;
  const std::size_t n_, nc_;
  const bool adaptive_;
  const bool time_schedule_;
  const double h_max_, out_dt_, ctl_dt_, t_eps_;

  TripResult r_;
  TrainState s_;
  // events the steps land on exactly: samples, driver actions, schedule keys, the end
  std::int64_t k_out_ = 0, k_ctl_ = 0;
  double h_try_;          // next step length the controller proposes
  double last_h_;         // length of the step just taken
  double last_t_ = 0.0;   // time at its end
  // The part of the state a step changes, as it was at the start of the step just
  // taken: what a rejected step or a breakaway redo restores. (Controls, driver and
  // brake state change only between steps, so they are not copied every step.)
  struct StepStart {
    double t_s = 0.0;
    std::int64_t step = 0, stick_events = 0;
    std::vector<double> x, v;
    std::vector<std::uint8_t> stuck;
    WorkIntegrals work;
    void Save(const TrainState& s) {
      t_s = s.t_s;
      step = s.step;
      stick_events = s.stick_events;
      x = s.x;
      v = s.v;
      stuck = s.stuck;
      work = s.work;
    }
    void Restore(TrainState& s) const {
      s.t_s = t_s;
      s.step = step;
      s.stick_events = stick_events;
      s.x = x;
      s.v = v;
      s.stuck = stuck;
      s.work = work;
    }
  };
  StepStart prev_;
  bool have_prev_ = false;
  std::vector<double> prev_force_;  // coupler forces at the previous step
  // breakaway events: per held vehicle, hold - |drive| at the start of the step just
  // taken (>= 0), and the vehicles released at the current instant
  std::vector<double> hold_margin_;
  std::vector<std::uint8_t> released_;
  bool any_stuck_ = false;
  bool last_application_avoidable_ = false;  // the latest new air-brake application
  bool driver_ended_ = false;                // kExternal: OnControl returned false
  // energies at the start, for the ledger
  double KE0_, PE0_, U0_, front0_;
  std::chrono::steady_clock::time_point wall_last_;
};

TripLoop::TripLoop(const TrainModel& m, Workspace& ws, TripObserver* observer)
    : m_(m),
      ws_(ws),
      observer_(observer),
      so_(m.solver),
      n_(m.n_vehicles()),
      nc_(m.n_connections()),
      adaptive_(so_.adaptive && IsRosenbrock(so_.scheme)),
      time_schedule_(m.driving.mode == DrivingMode::kSchedule &&
                     m.driving.schedule.axis() == ScheduleAxis::kTime),
      h_max_(adaptive_ ? so_.max_step_s : so_.step_s),
      out_dt_(so_.output_interval_s),
      ctl_dt_(m.driving.driver.control_interval_s),
      t_eps_(1e-9 * h_max_),
      s_(InitialState(m)),
      h_try_(adaptive_ ? std::min(so_.step_s, h_max_) : h_max_),
      last_h_(h_max_),
      prev_force_(nc_, 0.0),
      hold_margin_(n_, 0.0),
      released_(n_, 0) {
  // nothing of an earlier trip (other model, stale route hints) may reach this one
  ws_.Resize(m_);
  Envelopes& env = r_.envelopes;
  env.max_force_N.assign(nc_, -INFINITY);
  env.min_force_N.assign(nc_, INFINITY);
  env.max_deflection_m.assign(nc_, -INFINITY);
  env.min_deflection_m.assign(nc_, INFINITY);
  env.max_abs_acceleration_mps2.assign(n_, 0.0);
  KE0_ = KineticEnergy(m_, s_.v);
  PE0_ = PotentialEnergy(m_, s_.x);
  U0_ = StoredGearEnergy(m_, s_.x);
  front0_ = s_.x[0];
  wall_last_ = std::chrono::steady_clock::now();
}

TripResult TripLoop::Run() {
  for (;;) {
    const bool clamped = StickSlip();
    const Controls before = s_.controls;
    SetControls();
    StartBrakeWaves();
    // forces again when a vehicle was brought to rest or a control moved
    if (clamped || !(s_.controls == before)) EvaluateAtState();
    r_.controls.Append(s_.t_s, s_.controls);
    if (Diverged()) break;
    SearchPeaks();
    Sample();
    if (Ended()) break;
    ReportProgress();
    Advance();
  }
  Finish();
  return std::move(r_);
}

// Stage: stick/slip (docs/model.md). A vehicle held at the start of a step is pinned
// while its net driving force stays within its hold (starting resistance plus brake).
// If the forces at the end of the step exceed it, the breakaway is an event: the
// instant is located by linear interpolation of hold - |drive| over the step, the
// step is redone up to that instant with the vehicle still held, and the vehicle is
// released there. (When that instant is within solver.min_step_s of the step start,
// the step is redone with the vehicle free from its start instead.) No impulse is
// lost: the two-wagon impact conserves momentum to round-off. Then vehicles coming to
// rest are held by their starting resistance (UpdateStick). On return ws_ holds the
// forces at s_ as it was before that clamp; true: a velocity was clamped to zero, so
// they are stale.
bool TripLoop::StickSlip() {
  std::fill(released_.begin(), released_.end(), 0);
  if (have_prev_) {
    for (int redo = 0;; ++redo) {
      EvaluateAtState();
      if (!any_stuck_) break;
      // earliest breakaway within the step just taken, as a fraction of it
      double theta = 1.0;
      bool broke = false;
      for (std::size_t i = 0; i < n_; ++i) {
        if (!s_.stuck[i]) continue;
        const double margin = ws_.hold_N[i] - std::abs(ws_.drive_N[i]);
        if (margin >= 0.0) continue;
        broke = true;
        theta = std::min(theta, hold_margin_[i] / (hold_margin_[i] - margin));
      }
      if (!broke || redo > static_cast<int>(n_)) break;
      const double h_event = theta * last_h_;
      const bool locate = h_event >= so_.min_step_s && last_h_ - h_event >= so_.min_step_s;
      // the vehicles that break at the located instant (or, unlocated, in this step)
      std::vector<std::uint8_t>& rel = released_;
      for (std::size_t i = 0; i < n_; ++i) {
        if (!s_.stuck[i]) continue;
        const double margin = ws_.hold_N[i] - std::abs(ws_.drive_N[i]);
        if (margin >= 0.0) continue;
        const double th = hold_margin_[i] / (hold_margin_[i] - margin);
        if (!locate || th <= theta * (1.0 + 1e-9)) rel[i] = 1;
      }
      prev_.Restore(s_);
      EvaluateAtState();
      if (locate) {
        // up to the breakaway with every vehicle still held, then release
        Step(m_, s_, ws_, h_event);
        ++s_.step;
        s_.t_s = prev_.t_s + h_event;
        last_h_ = h_event;
        last_t_ = s_.t_s;
        for (std::size_t i = 0; i < n_; ++i)
          if (rel[i]) s_.stuck[i] = 0;
        EvaluateAtState();
        break;
      }
      for (std::size_t i = 0; i < n_; ++i)
        if (rel[i]) prev_.stuck[i] = s_.stuck[i] = 0;
      Step(m_, s_, ws_, last_h_);
      ++s_.step;
      s_.t_s = last_t_;
    }
  } else {
    EvaluateAtState();
  }
  return UpdateStick(m_, s_, ws_, have_prev_ ? prev_.v : s_.v, released_);
}

// Stage: controls for this step. The driver acts on its control grid; a schedule is
// read at every step (by time or by lead front position).
void TripLoop::SetControls() {
  const bool act = s_.t_s >= static_cast<double>(k_ctl_) * ctl_dt_ - t_eps_;
  if (act) ++k_ctl_;
  if (m_.driving.mode == DrivingMode::kExternal) {
    if (act && observer_ && !observer_->OnControl(m_, s_, ws_, s_.controls)) driver_ended_ = true;
    return;
  }
  if (m_.driving.mode == DrivingMode::kSchedule || (m_.driving.mode == DrivingMode::kAuto && act)) {
    switch (m_.driving.mode) {
      case DrivingMode::kNone: s_.controls = Controls{}; break;
      case DrivingMode::kSchedule: {
        const ControlSchedule& sch = m_.driving.schedule;
        const double key = sch.axis() == ScheduleAxis::kTime ? s_.t_s : s_.x[0] + 0.5 * m_.length_m[0];
        s_.controls = sch.At(key);
        break;
      }
      case DrivingMode::kAuto: s_.controls = AutoDrive(m_, s_.x.data(), s_.v.data(), s_.t_s, s_.driver); break;
      case DrivingMode::kExternal: break;  // set above
    }
  }
}

// Stage: brake waves. A new brake-valve command starts its wave along the train,
// Eqs. (2)-(6); applications are counted in the summary (first and last application,
// longest delay).
void TripLoop::StartBrakeWaves() {
  if (!m_.air_brake.enabled || s_.controls.brake == s_.brake.command) return;
  TripSummary& sum = r_.summary;
  const bool was_applied = s_.brake.in_emergency || s_.brake.applied_reduction_Pa > 0.0;
  s_.brake.last_wave_applied = false;
  ApplyBrakeCommand(m_.air_brake, m_.brake_position_m, s_.controls.brake, s_.t_s, s_.brake);
  if (s_.brake.last_wave_applied) {
    ++sum.brake_applications;
    if (sum.first_brake_time_s < 0.0) sum.first_brake_time_s = s_.t_s;
    if (!was_applied) {  // a new application, not a graduation
      ++sum.air_applications;
      // avoidable: the dynamic brake was not at full, where the locomotives had one to give
      double db_cap = 0.0;
      for (std::size_t j = 0; j < m_.locos.size(); ++j)
        db_cap += DynamicBrakeForce(m_.locos[j], m_.mass_kg[m_.loco_vehicle[j]], 1.0, s_.v[m_.loco_vehicle[j]]);
      last_application_avoidable_ = db_cap > 0.0 && s_.controls.dynamic_brake < 1.0;
      if (last_application_avoidable_) ++sum.avoidable_applications;
      sum.last_application_time_s = s_.t_s;
      sum.last_application_position_m = s_.x[0] + 0.5 * m_.length_m[0];
    }
    for (const CylinderState& c : s_.brake.cylinders) sum.max_brake_delay_s = std::max(sum.max_brake_delay_s, c.delay_s);
  }
}

// Stage: divergence guards. Non-finite states, accelerations or coupler forces above
// the solver limits end the trip as diverged (true), with the first offender named.
bool TripLoop::Diverged() {
  // one branch-free pass (NaN fails every comparison); the offender is named below
  const double a_lim = m_.solver.max_abs_acceleration_mps2, f_lim = m_.solver.max_abs_force_N;
  bool bad = false;
#if defined(HAULSIM_AVX2_KERNEL)
  if (ConnectionKernelVectorised()) {
    bad = kernel::AnyOutOfBoundsAvx2(s_.x.data(), s_.v.data(), ws_.accel_mps2.data(), n_, a_lim,
                                     ws_.coupler_N.data(), nc_, f_lim);
  } else
#endif
  {
    for (std::size_t i = 0; i < n_; ++i)
      bad |= !(std::abs(s_.x[i]) < INFINITY) | !(std::abs(s_.v[i]) < INFINITY) | !(std::abs(ws_.accel_mps2[i]) <= a_lim);
    for (std::size_t i = 0; i < nc_; ++i) bad |= !(std::abs(ws_.coupler_N[i]) <= f_lim);
  }
  if (!bad) return false;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!std::isfinite(s_.x[i]) || !std::isfinite(s_.v[i]) || !std::isfinite(ws_.accel_mps2[i]) ||
        std::abs(ws_.accel_mps2[i]) > m_.solver.max_abs_acceleration_mps2) {
      std::ostringstream os;
      os << "diverged at t = " << s_.t_s << " s: vehicle " << i << " acceleration " << ws_.accel_mps2[i]
         << " m/s^2 (limit solver.max_abs_acceleration_mps2 = " << m_.solver.max_abs_acceleration_mps2
         << "); reduce solver.step_s";
      r_.status = TripStatus::kDiverged;
      r_.message = os.str();
      break;
    }
  }
  for (std::size_t i = 0; i < nc_ && r_.status != TripStatus::kDiverged; ++i) {
    if (!std::isfinite(ws_.coupler_N[i]) || std::abs(ws_.coupler_N[i]) > m_.solver.max_abs_force_N) {
      std::ostringstream os;
      os << "diverged at t = " << s_.t_s << " s: connection " << i << " force " << ws_.coupler_N[i]
         << " N (limit solver.max_abs_force_kN = " << m_.solver.max_abs_force_N / 1000.0 << ")";
      r_.status = TripStatus::kDiverged;
      r_.message = os.str();
    }
  }
  return r_.status == TripStatus::kDiverged;
}

// One value of connection i (force F, deflection d) at route position pos and time t
// into its envelope and into the trip's draft and buff maxima.
void TripLoop::Record(std::size_t i, double F, double d, double pos, double t) {
  Envelopes& env = r_.envelopes;
  TripSummary& sum = r_.summary;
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
}

// Stage: peak search. Envelopes and extremes; a connection that turned round within
// the last step (d(delta)/dt changed sign) has its force peak between the step points,
// which is found on the cubic Hermite interpolant of delta over the step. Then the
// step point itself, and the per-vehicle extremes (acceleration, speed, overspeed,
// cylinder pressure).
void TripLoop::SearchPeaks() {
  Envelopes& env = r_.envelopes;
  TripSummary& sum = r_.summary;
  // the element-wise loops (step_loops.h) four at a time where the processor has AVX2
  const kernel::LoopTable& loops = Loops();
  double* turned = ws_.error_flags.data();  // free between steps
  if (have_prev_) loops.turns(nc_, prev_.v.data(), ws_.delta_rate_mps.data(), turned);
  // the connections that turned, listed without branches (most did not)
  std::size_t n_turned = 0;
  std::size_t* turned_at = ws_.turned_index.data();
  for (std::size_t i = 0; i < nc_ && have_prev_; ++i) {
    turned_at[n_turned] = i;
    n_turned += turned[i] != 0.0 ? 1 : 0;
  }
  for (std::size_t t = 0; t < n_turned; ++t) {
    const std::size_t i = turned_at[t];
    const double r0 = prev_.v[i] - prev_.v[i + 1], r1 = ws_.delta_rate_mps[i];
    // only where the step could hold a new extreme of this connection
    const double F0 = prev_force_[i], F1 = ws_.coupler_N[i];
    const double dF = std::abs(F1 - F0) + 0.1 * std::max(std::abs(F0), std::abs(F1)) + 1.0;
    if (std::max(F0, F1) + dF < env.max_force_N[i] && std::min(F0, F1) - dF > env.min_force_N[i]) continue;
    const double d0 = prev_.x[i] - prev_.x[i + 1] - m_.spacing_m[i], d1 = ws_.delta_m[i];
    const double h = last_h_;
    for (int k = 1; k < 16; ++k) {
      const double u = k / 16.0;
      const double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
      const double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
      const double d = h00 * d0 + h10 * h * r0 + h01 * d1 + h11 * h * r1;
      const double rate = ((6 * u * u - 6 * u) * d0 + (3 * u * u - 4 * u + 1) * h * r0 +
                           (-6 * u * u + 6 * u) * d1 + (3 * u * u - 2 * u) * h * r1) / h;
      const double F = EvaluateConnection(m_.connections[i], d, rate).F_N;
      Record(i, F, d, 0.5 * (s_.x[i] + s_.x[i + 1]), s_.t_s - (1.0 - u) * h);
    }
  }
  // the step point: envelopes, then the trip's draft and buff maxima from the
  // largest and smallest force of this step (the same as Record per connection)
  const double* force = ws_.coupler_N.data();
  const double* defl = ws_.delta_m.data();
  double hi = -INFINITY, lo = INFINITY;
  loops.envelopes(nc_, force, defl, env.max_force_N.data(), env.min_force_N.data(), env.max_deflection_m.data(),
                  env.min_deflection_m.data(), prev_force_.data(), &hi, &lo);
  // the first connection holding a new trip maximum (as Record in order would find)
  for (const double extreme : {hi, lo}) {
    if (!(extreme > sum.max_draft_force_N || -extreme > sum.max_buff_force_N)) continue;
    const std::size_t i = static_cast<std::size_t>(std::find(force, force + nc_, extreme) - force);
    if (i < nc_) Record(i, force[i], defl[i], 0.5 * (s_.x[i] + s_.x[i + 1]), s_.t_s);
  }
  // the vehicles: acceleration envelopes, then the trip's extremes. ws_ holds the
  // forces at s_, so each vehicle's route segment is the hint of that evaluation.
  const double* accel = ws_.accel_mps2.data();
  const double* v = s_.v.data();
  loops.acceleration_envelopes(n_, accel, env.max_abs_acceleration_mps2.data());
  double a_max = sum.max_abs_acceleration_mps2, v_max = sum.max_speed_mps, over = sum.max_overspeed_mps;
  int a_vehicle = sum.max_acceleration_vehicle;
  const RoutePoint* points = m_.route.Tables().points;
  const std::size_t* hint = ws_.route_hint.data();
  for (std::size_t i = 0; i < n_; ++i) {
    const double a = std::abs(accel[i]);
    if (a > a_max) {
      a_max = a;
      a_vehicle = static_cast<int>(i);
    }
    const double speed = std::abs(v[i]);
    v_max = std::max(v_max, speed);
    over = std::max(over, speed - points[hint[i]].speed_limit_mps);  // Route::SpeedLimitIn
  }
  sum.max_abs_acceleration_mps2 = a_max;
  sum.max_acceleration_vehicle = a_vehicle;
  sum.max_speed_mps = v_max;
  sum.max_overspeed_mps = over;
  if (!s_.brake.idle) {
    const double* p = ws_.brake_pressure_Pa.data();
    for (std::size_t i = 0; i < n_; ++i) sum.max_cylinder_pressure_Pa = std::max(sum.max_cylinder_pressure_Pa, p[i]);
  }
}

// Stage: sampling. The observer sees the state (and ws_ with its forces) at t = 0 and
// at every output interval; the steps land on those times exactly.
void TripLoop::Sample() {
  if (s_.t_s >= static_cast<double>(k_out_) * out_dt_ - t_eps_) {
    ++k_out_;
    if (observer_) observer_->OnSample(m_, s_, ws_);
  }
}

// Stage: end conditions. Sets the status and message and returns true when the trip
// is over.
bool TripLoop::Ended() {
  const double front = s_.x[0] + 0.5 * m_.length_m[0];
  if (front >= m_.route.end_m()) {
    r_.status = TripStatus::kCompleted;
    r_.message = "lead reached the end of the route";
    return true;
  }
  if (driver_ended_) {
    r_.status = TripStatus::kStopped;
    r_.message = "the driver ended the trip";
    return true;
  }
  if (m_.driving.mode == DrivingMode::kAuto && s_.driver.stopping && AllAtRest(s_)) {
    r_.status = TripStatus::kStopped;
    r_.message = "train stopped at the end of the route";
    return true;
  }
  // a schedule ends when the train, having moved, has come to rest with no traction
  // after its last key (a replayed recording therefore ends where the run stopped);
  // a train that never moves (a brake rig) runs to solver.max_time_s
  const bool past_last_key =
      m_.driving.mode == DrivingMode::kSchedule &&
      (time_schedule_ ? s_.t_s >= m_.driving.schedule.keys().back() : front >= m_.driving.schedule.keys().back());
  if (past_last_key && r_.summary.max_speed_mps > 0.1 && s_.controls.traction == 0.0 && AllAtRest(s_)) {
    r_.status = TripStatus::kStopped;
    r_.message = "train at rest after the last schedule entry";
    return true;
  }
  if (s_.t_s >= so_.max_time_s - t_eps_) {
    r_.status = TripStatus::kTimeLimit;
    r_.message = "reached solver.max_time_s";
    return true;
  }
  return false;
}

// Part of sampling: about once a wall second, the observer hears the fraction done
// (of the route or of solver.max_time_s, whichever is further).
void TripLoop::ReportProgress() {
  if (!observer_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - wall_last_ > std::chrono::seconds(1)) {
    wall_last_ = now;
    const double front = s_.x[0] + 0.5 * m_.length_m[0];
    const double by_route = (front - m_.initial.front_position_m) /
                            std::max(1.0, m_.route.end_m() - m_.initial.front_position_m);
    const double by_time = s_.t_s / m_.solver.max_time_s;
    observer_->OnProgress(std::clamp(std::max(by_route, by_time), 0.0, 1.0), s_);
  }
}

// The next time a step must land on: a sample, the end, the driver's control grid or
// (time schedules) the next key after t.
double TripLoop::NextEvent(double t) const {
  double e = std::min(static_cast<double>(k_out_) * out_dt_, so_.max_time_s);
  // every mode lands on the driver's control grid, so a recorded run replayed as a
  // schedule takes exactly the same steps
  e = std::min(e, static_cast<double>(k_ctl_) * ctl_dt_);
  if (time_schedule_) {
    const auto& keys = m_.driving.schedule.keys();
    auto it = std::upper_bound(keys.begin(), keys.end(), t + 1e-12);
    if (it != keys.end()) e = std::min(e, *it);
  }
  return e;
}

// Stage: step control. Advance: one step (adaptive: repeated with a shorter step until
// its local error is within tolerance), landing exactly on the next event. prev_ keeps
// the state the step started from, for the breakaway redo and the peak search.
void TripLoop::Advance() {
  prev_.Save(s_);
  have_prev_ = true;
  any_stuck_ = AnyHeld(s_.stuck);
  for (std::size_t i = 0; i < n_ && any_stuck_; ++i) {
    if (!s_.stuck[i]) continue;
    hold_margin_[i] = std::max(0.0, ws_.hold_N[i] - std::abs(ws_.drive_N[i]));
  }
  const double t_next = NextEvent(s_.t_s);
  for (;;) {
    double h = std::min(h_try_, h_max_);
    bool lands = false;
    if (s_.t_s + h >= t_next - t_eps_) {
      h = t_next - s_.t_s;
      lands = true;
    }
    const double err = Step(m_, s_, ws_, h);
    if (adaptive_ && err > 1.0 && h > so_.min_step_s) {
      ++r_.summary.rejected_steps;
      // reject: restore and retry with a shorter step (order-2 controller)
      h_try_ = std::max(so_.min_step_s, h * std::max(0.2, 0.9 / std::sqrt(err)));
      prev_.Restore(s_);
      if (IsRosenbrock(so_.scheme)) {
        // the stage-1 forces and Jacobian of the start state are still at hand
        std::copy(ws_.force_start_N.begin(), ws_.force_start_N.end(), ws_.force_N.begin());
        ws_.power = ws_.power_start;
      } else {
        EvaluateAtState();
      }
      continue;
    }
    if (adaptive_) {
      const double grow = err > 0.0 ? std::min(2.0, 0.9 / std::sqrt(err)) : 2.0;
      if (!lands || grow < 1.0) h_try_ = std::max(so_.min_step_s, h * grow);
      CountBound(lands, h);
    }
    last_h_ = h;
    last_t_ = lands ? t_next : s_.t_s + h;
    s_.t_s = last_t_;
    ++s_.step;
    break;
  }
}

// Part of step control: what bounded the accepted step of length h (TripSummary).
void TripLoop::CountBound(bool landed, double h) {
  TripSummary& sum = r_.summary;
  const Workspace::StepErrors& e = ws_.step_errors;
  if (landed) {
    ++sum.steps_bounded_by_event;
  } else if (h >= h_max_) {
    ++sum.steps_bounded_by_max_step;
  } else if (e.velocity >= e.force && e.velocity >= e.rate) {
    ++sum.steps_bounded_by_velocity;
  } else if (e.force >= e.rate) {
    ++sum.steps_bounded_by_force;
  } else {
    ++sum.steps_bounded_by_rate;
  }
}

// After the loop: the final sample, the summary totals, envelopes of connections that
// never saw a finite value set to zero, and the energy ledger.
void TripLoop::Finish() {
  // final sample so histories end at the last state
  if (observer_ && r_.status != TripStatus::kDiverged &&
      s_.t_s > static_cast<double>(k_out_ - 1) * out_dt_ + t_eps_)
    observer_->OnSample(m_, s_, ws_);

  TripSummary& sum = r_.summary;
  Envelopes& env = r_.envelopes;
  r_.final_brake = s_.brake;
  sum.trip_time_s = s_.t_s;
  sum.distance_m = s_.x[0] - front0_;
  if (r_.status == TripStatus::kStopped && sum.last_application_time_s >= 0.0)
    sum.stopping_distance_m = s_.x[0] + 0.5 * m_.length_m[0] - sum.last_application_position_m;
  sum.steps = s_.step;
  // the final stop: the application still on when the trip ends stopped
  sum.applications_before_stop = sum.air_applications;
  const bool brake_on = s_.brake.in_emergency || s_.brake.applied_reduction_Pa > 0.0;
  if (r_.status == TripStatus::kStopped && brake_on && sum.air_applications > 0) {
    --sum.applications_before_stop;
    if (last_application_avoidable_) --sum.avoidable_applications;
  }
  for (std::size_t i = 0; i < nc_; ++i) {
    if (!std::isfinite(env.max_force_N[i])) env.max_force_N[i] = env.min_force_N[i] = 0.0;
    if (!std::isfinite(env.max_deflection_m[i])) env.max_deflection_m[i] = env.min_deflection_m[i] = 0.0;
  }

  // energy ledger, Eqs. (7)-(9)
  EnergyLedger& E = r_.energy;
  const WorkIntegrals& w = s_.work;
  E.traction = w.traction;
  E.dynamic_brake = w.dynamic_brake;
  E.propulsion_resistance = w.propulsion;
  E.curving_resistance = w.curving;
  E.air_brake = w.air_brake;
  E.gravitational = PotentialEnergy(m_, s_.x) - PE0_;
  E.kinetic = KineticEnergy(m_, s_.v) - KE0_;
  E.draft_gear_stored = StoredGearEnergy(m_, s_.x) - U0_;
  E.draft_gear = w.gear - E.draft_gear_stored;
  E.balance_residual = E.traction - (E.dynamic_brake + E.propulsion_resistance + E.curving_resistance +
                                     E.air_brake + E.gravitational + E.kinetic + E.draft_gear +
                                     E.draft_gear_stored);
}

}  // namespace

TripResult RunTrip(const TrainModel& m, Workspace& ws, TripObserver* observer) {
  return TripLoop(m, ws, observer).Run();
}

TripResult RunTrip(const TrainModel& m, TripObserver* observer) {
  Workspace ws;  // sized by the run
  return RunTrip(m, ws, observer);
}

}  // namespace haulsim
