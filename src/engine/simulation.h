// Single-trip simulation: state, workspace, step, and the trip loop.
//
// Step(model, state, workspace) advances one solver step; nothing is allocated
// inside it. RunTrip drives the loop, one named stage after another (stick/slip,
// controls, brake waves, divergence guards, peak search, sampling, end conditions,
// step control; see simulation.cc), and closes the energy ledger.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/chain_solver.h"
#include "engine/controls.h"
#include "engine/driver.h"
#include "engine/energy.h"
#include "engine/train_model.h"

namespace haulsim {

// Small and copyable: what changes during a trip.
struct TrainState {
  double t_s = 0.0;
  std::int64_t step = 0;
  std::vector<double> x;              // vehicle centre positions along the route (m)
  std::vector<double> v;              // velocities (m/s)
  std::vector<std::uint8_t> stuck;    // 1: at rest and held by starting resistance
  Controls controls;
  DriverState driver;
  WorkIntegrals work;
  AirBrakeState brake;                // cylinder pressure phases per vehicle
  std::int64_t stick_events = 0;      // count of vehicles coming to rest
};

// Power of each force group at one evaluation (W).
struct PowerTerms {
  double traction = 0.0, dynamic_brake = 0.0, propulsion = 0.0, curving = 0.0, air_brake = 0.0;
  double gear = 0.0;           // sum of F_i d(delta_i)/dt
  double gear_loading = 0.0;   // part of `gear` with F d(delta)/dt > 0
};

// Per-thread scratch, sized from the model. One workspace can serve many trips, of
// one model or of several: RunTrip(m, ws, ...) calls Resize(m) before it starts.
struct Workspace {
  Workspace() = default;  // empty; RunTrip(m, ws, ...) sizes it
  explicit Workspace(const TrainModel& m);
  // Sizes every array to m and fills it with zeros, so the workspace is in the same
  // state as a new Workspace(m) (route hints included). Vectors keep their capacity:
  // nothing is allocated unless m has more vehicles than the workspace held before.
  void Resize(const TrainModel& m);
  // force evaluation outputs (vehicles)
  std::vector<double> force_N, accel_mps2, drive_N, hold_N, brake_pressure_Pa;
  std::vector<double> curving_ratio;  // scratch: w_r / 1000 of each vehicle's track
  std::vector<double> propulsion_W, curving_W;  // scratch: each vehicle's resistance powers
  // force evaluation outputs (connections)
  std::vector<double> delta_m, delta_rate_mps, coupler_N, K_N_per_m, C_Ns_per_m;
  std::vector<double> friction_decay;  // scratch: exp(-|v| / v_s) of each connection
  std::vector<double> air_brake_W;     // scratch: each vehicle's brake power
  std::vector<double> error_flags;     // scratch of the step's error estimate (connections)
  PowerTerms power;
  // rosenbrock2: the local error of the step just tried, each criterion's largest
  // ratio to its tolerance (the step is accepted when all three are <= 1)
  struct StepErrors {
    double velocity = 0.0, force = 0.0, rate = 0.0;
  } step_errors;
  std::vector<std::size_t> route_hint;  // per vehicle: last route segment
  std::vector<std::size_t> turned_index;  // scratch of the peak search, per connection
  // integrator stages
  std::vector<double> x1, v1, k1x, k1v, k2x, k2v, k3x, k3v;
  // rosenbrock2: the forces and powers of stage 1 (at the step's start), kept so a
  // rejected step is retried without evaluating them again (the Jacobian arrays
  // K_N_per_m and C_Ns_per_m are only written by evaluations with the Jacobian)
  std::vector<double> force_start_N;
  PowerTerms power_start;
  // the tridiagonal system (chain_solver.h): its factors and right-hand side
  chain::Factors tri;
  std::vector<double> tri_r;
  std::vector<double> chain_terms;  // scratch: the coupler terms of the system's right-hand side
};

// Initial state from model.initial (positions from the front position and spacing).
TrainState InitialState(const TrainModel& m);

// Evaluates every force at positions x, velocities v and time t, with the controls,
// hold flags and brake state of `s`; fills ws force/connection arrays and ws.power;
// with `jacobian`, also dF/d(delta) and dF/d(delta_dot) per connection (clamped >= 0).
void EvaluateForces(const TrainModel& m, const TrainState& s, const double* x, const double* v, double t,
                    Workspace& ws, bool jacobian);

// Elastic energy stored in all connections at the given positions.
double StoredGearEnergy(const TrainModel& m, const std::vector<double>& x);
// Kinetic and potential energy.
double KineticEnergy(const TrainModel& m, const std::vector<double>& v);
double PotentialEnergy(const TrainModel& m, const std::vector<double>& x);

// One solver step of length h with state.controls; ws must hold EvaluateForces at the
// current state with jacobian (RunTrip's loop guarantees it). Does not advance t_s.
// Returns the scaled local error estimate (<= 1: within tolerance) for rosenbrock2,
// 0 for the fixed-step schemes.
double Step(const TrainModel& m, TrainState& s, Workspace& ws, double h);

enum class TripStatus { kCompleted, kStopped, kTimeLimit, kDiverged };
const char* TripStatusName(TripStatus s);

struct TripSummary {
  double trip_time_s = 0.0;
  double distance_m = 0.0;
  double max_draft_force_N = 0.0;
  int max_draft_connection = -1;
  double max_draft_position_m = 0.0;  // route position of that connection
  double max_draft_time_s = 0.0;
  double max_buff_force_N = 0.0;      // positive magnitude
  int max_buff_connection = -1;
  double max_buff_position_m = 0.0;
  double max_buff_time_s = 0.0;
  double max_abs_acceleration_mps2 = 0.0;
  int max_acceleration_vehicle = -1;
  double max_speed_mps = 0.0;
  double max_overspeed_mps = 0.0;     // largest excess of any vehicle over its limit
  std::int64_t steps = 0;
  // Adaptive rosenbrock2: the steps retried shorter, and every accepted step by what
  // bounded it: landing on an event (a sample, a driver action, a schedule key, the
  // end), max_step_s, or else the error criterion nearest its tolerance in that
  // step. The five counts add up to `steps`; fixed-step runs leave them all 0.
  std::int64_t rejected_steps = 0;
  std::int64_t steps_bounded_by_event = 0;
  std::int64_t steps_bounded_by_max_step = 0;
  std::int64_t steps_bounded_by_velocity = 0;  // tolerance_mps + relative_tolerance |v|
  std::int64_t steps_bounded_by_force = 0;     // force_tolerance_kN on a connection
  std::int64_t steps_bounded_by_rate = 0;      // tolerance_mps on a connection's rate
  // air brake
  double first_brake_time_s = -1.0;      // first automatic-brake application (-1: none)
  double last_application_time_s = -1.0;     // the application (from release) before the end
  double last_application_position_m = 0.0;  // lead front position then
  double stopping_distance_m = -1.0;     // lead travel from that application to the stop (-1: did not stop)
  double max_brake_delay_s = 0.0;        // largest t_di of any application
  double max_cylinder_pressure_Pa = 0.0;
  std::int64_t brake_applications = 0;   // automatic-brake commands that applied or graduated
  // new applications (from the released state; graduations not counted), and of
  // them, the avoidable ones: made while the dynamic brake was not at full (with
  // locomotives that have one). The final stop, an application still on when the
  // trip ends stopped, counts in air_applications but is never avoidable.
  std::int64_t air_applications = 0;
  std::int64_t applications_before_stop = 0;  // air_applications less the final stop
  std::int64_t avoidable_applications = 0;
};

struct Envelopes {
  std::vector<double> max_force_N, min_force_N, max_deflection_m, min_deflection_m;  // per connection
  std::vector<double> max_abs_acceleration_mps2;                                     // per vehicle
};

struct TripResult {
  TripStatus status = TripStatus::kCompleted;
  std::string message;
  TripSummary summary;
  EnergyLedger energy;
  Envelopes envelopes;
  ControlRecord controls;
  AirBrakeState final_brake;  // brake state at the end (delays and rates of the last command)
};

// Receives samples at the output interval and progress; implemented by io/app.
class TripObserver {
 public:
  virtual ~TripObserver() = default;
  // Called at t = 0 and every output interval, with ws holding the forces of `s`.
  virtual void OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) = 0;
  // Called about every wall second with the fraction of the route or time done.
  virtual void OnProgress(double /*fraction*/, const TrainState& /*s*/) {}
  // driving.mode = kExternal only: called at t = 0 and at every driver action (the
  // control grid of driving.auto.control_interval_s, which every mode's steps land
  // on), with ws holding the forces of `s`. Sets `controls` for the steps that follow
  // (they are recorded at this instant in TripResult.controls); false ends the trip
  // there (status kStopped, "the driver ended the trip").
  virtual bool OnControl(const TrainModel& /*m*/, const TrainState& /*s*/, const Workspace& /*ws*/,
                         Controls& /*controls*/) {
    return true;
  }
};

// Runs one trip of m from m.initial until the lead reaches the route end, the train
// stops, solver.max_time_s passes or the solution diverges.
//
// The caller's workspace is resized to m and reset first (Workspace::Resize), so one
// workspace reused over many trips (say, the evaluations of a calibration) gives
// results bit-identical to a fresh one and is not reallocated once it has held the
// largest model.
TripResult RunTrip(const TrainModel& m, Workspace& ws, TripObserver* observer = nullptr);
// The same with a workspace of its own.
TripResult RunTrip(const TrainModel& m, TripObserver* observer = nullptr);

}  // namespace haulsim
