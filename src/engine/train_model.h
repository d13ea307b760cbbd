// TrainModel: everything about one trip that does not change while it runs.
// Immutable once built and validated; every engine function takes it by const&.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/air_brake.h"
#include "engine/connection_batch.h"
#include "engine/controls.h"
#include "engine/draft_gear.h"
#include "engine/forces.h"
#include "engine/route.h"

namespace haulsim {

enum class VehicleKind : std::uint8_t { kWagon, kLocomotive };

// A vehicle type (library entry after overrides), in SI.
struct VehicleType {
  std::string name;
  VehicleKind kind = VehicleKind::kWagon;
  double mass_kg = 100e3;
  double length_m = 12.0;
  double rotating_mass_fraction = 0.0;     // inertia = m (1 + fraction)
  DavisCoefficients davis;
  double starting_resistance_ratio = 3.5e-3;  // N/N (3.5 N/kN)
  LocomotiveParams loco;                   // used when kind == kLocomotive
  BrakeRigging brake;                      // air brake rigging and shoes
};

enum class IntegrationScheme { kRosenbrock2, kRosenbrock2Midpoint, kRungeKutta4, kSymplecticEuler };
// The two adaptive Rosenbrock-W schemes (integrator.cc).
inline bool IsRosenbrock(IntegrationScheme s) {
  return s == IntegrationScheme::kRosenbrock2 || s == IntegrationScheme::kRosenbrock2Midpoint;
}
const char* SchemeName(IntegrationScheme s);

// rosenbrock2's local error estimate (docs/integration.md, "Error control"): the
// difference from the embedded first-order solution as it is (kPlain), or filtered by
// W^-1 for the velocity and force criteria (kFiltered), which discounts the stiff
// components the L-stable scheme damps anyway. The rate criterion is never filtered.
enum class ErrorEstimate { kPlain, kFiltered };
const char* ErrorEstimateName(ErrorEstimate e);

struct SolverOptions {
  IntegrationScheme scheme = IntegrationScheme::kRosenbrock2Midpoint;  // docs/performance.md, item 15
  ErrorEstimate error_estimate = ErrorEstimate::kPlain;
  double step_s = 0.005;         // the step (fixed schemes); adaptive: the first step tried
  double max_step_s = 0.5;       // adaptive: the largest step
  // Adaptive step control (the two rosenbrock2 schemes only, docs/integration.md): the local error of
  // every velocity must stay within tolerance_mps + relative_tolerance |v|, and the
  // local error of every connection force within force_tolerance_N.
  bool adaptive = true;
  double tolerance_mps = 1e-4;
  double relative_tolerance = 1e-4;
  double force_tolerance_N = 1000.0;
  double min_step_s = 1e-6;
  // Stick/slip (docs/model.md): a vehicle slower than this whose net driving force is
  // within its hold is brought to rest and held (a velocity band around zero, after
  // Karnopp), so a train standing on a grade does not creep.
  double rest_speed_mps = 1e-3;
  double output_interval_s = 1.0;
  double max_time_s = 4.0 * 3600.0;  // hard stop
  // Divergence guards: a run stops with a reason when exceeded.
  double max_abs_force_N = 50e6;
  double max_abs_acceleration_mps2 = 1000.0;
};

// kExternal: the controls come from outside the engine, from
// TripObserver::OnControl at every driver action (`haulsim drive`, a person at the
// desk); no scenario file selects it.
enum class DrivingMode { kNone, kSchedule, kAuto, kExternal };

// Parameters of the automatic driver (see driver.h).
struct AutoDriverParams {
  double speed_margin_mps = 5.0 / 3.6;        // aim this far below the limit
  double planning_deceleration_mps2 = 0.05;   // for braking curves to lower limits ahead
  // braking curves count on this fraction of the dynamic brake's force, with the
  // grade and resistance between the train and the lower limit (docs/scenario.md)
  double brake_capability_fraction = 0.8;
  double anticipation_s = 20.0;               // the feed-forward reads the grade this far ahead
  double gain_per_mps = 0.5;                  // handle fraction per m/s of speed error
  double integral_gain_per_m = 0.01;          // handle fraction per (m/s * s)
  double handle_rate_per_s = 0.05;            // max handle movement per second
  double coast_time_s = 5.0;                  // dwell at idle when switching power <-> brake
  double control_interval_s = 0.5;            // how often the driver acts
  bool stop_at_end = true;                    // brake to a stop short of the route end
  double stop_margin_m = 50.0;                // stop this far before the end
  // air brake use (cycle braking when dynamic brake alone cannot hold the limit)
  bool use_air_brake = true;
  double apply_overspeed_mps = 2.0 / 3.6;     // apply when above target by this with DB saturated
  double release_underspeed_mps = 6.0 / 3.6;  // release when below target by this
  double min_hold_s = 40.0;                   // shortest application
  double recharge_time_s = 60.0;              // after a release, no re-application for this long
  double release_traction_delay_s = 30.0;     // after a release, no traction while the cylinders vent
  double graduate_interval_s = 20.0;          // further reduction after this long if still too fast
  double graduate_step_Pa = 20e3;             // size of a further reduction
  double stop_deceleration_mps2 = 0.12;       // planned deceleration of the final stop
};

struct DrivingOptions {
  DrivingMode mode = DrivingMode::kAuto;
  ControlSchedule schedule;
  AutoDriverParams driver;
};

enum class CouplerStart : std::uint8_t { kNeutral, kStretched, kBunched };

struct InitialConditions {
  double front_position_m = 0.0;      // lead vehicle's front on the route
  std::vector<double> speed_mps;      // per vehicle (n entries)
  CouplerStart couplers = CouplerStart::kNeutral;
};

// Per-vehicle constants of the force evaluation, derived from `vehicles` (one compact
// record per vehicle, so the right-hand side reads no VehicleType).
struct VehicleConstants {
  ResistanceConstants resistance;    // mass, -m g, Davis coefficients
  double hold_N = 0.0;               // starting resistance: ratio * m g
  double inv_inertia_per_kg = 0.0;   // 1 / (m (1 + rotating fraction)), for the acceleration output
};

// The vehicle constants of the resistance pass as a structure of arrays (entry i is
// vehicle i), for the vectorised pass (connection_kernel.h).
struct VehicleBatch {
  std::vector<double> mass_kg, davis_a, davis_b, davis_c, hold_N, inv_inertia_per_kg;
  std::vector<double> minus_weight_N;  // -m g, for the track pass
  // the brake rigging and shoe friction (BrakeRigging, ShoeFriction), the shoe count
  // as a double
  std::vector<double> piston_area_m2, rigging_ratio, rigging_efficiency, shoes, shoe_a, shoe_p, shoe_b, shoe_c,
      shoe_d, shoe_e;
};

// The model is built in two layers. The records (`types`, `gears` and the per-element
// copies `vehicles` and `connections`) hold every parameter as set; the arrays below
// them are what the integrator reads, derived from the records by DeriveArrays. A
// value set on a record takes effect after DeriveArrays (the io parameter table does
// both).
struct TrainModel {
  // Vehicle types and draft gears of the library (every entry, used or not).
  std::vector<VehicleType> types;
  std::vector<std::string> gear_names;
  std::vector<DraftGearParams> gears;
  // Per vehicle, lead first (vehicle 0): its type and its own parameters (a copy of
  // the type, then any per-vehicle values).
  std::vector<std::uint16_t> type_index;
  std::vector<VehicleType> vehicles;
  // Per connection (n - 1): connection i joins vehicle i and i + 1; its gear in the
  // library and its own parameters (the force evaluation reads their derived
  // constants, connection_constants, and the tables of look-up-table gears).
  std::vector<std::uint16_t> gear_index;
  std::vector<DraftGearParams> connections;

  // Derived per-vehicle arrays (structure of arrays), from `vehicles`.
  std::vector<double> mass_kg;
  std::vector<double> inertia_kg;   // mass incl. rotating allowance
  std::vector<double> length_m;
  std::vector<double> starting_resistance_ratio;
  std::vector<DavisCoefficients> davis;
  std::vector<int> loco_index;      // -1 for wagons, else index into locos
  std::vector<LocomotiveParams> locos;
  std::vector<int> loco_vehicle;    // vehicle index of each loco
  std::vector<VehicleConstants> vehicle_constants;
  VehicleBatch vehicle_batch;  // the same as a structure of arrays
  // Derived per-connection constants (DeriveConnection of each of `connections`).
  std::vector<ConnectionConstants> connection_constants;
  // The same as a structure of arrays for the vectorised evaluation (connection_batch.h).
  ConnectionBatch connection_batch;
  // Distance between the centres of vehicles i and i+1 at zero deflection.
  std::vector<double> spacing_m;
  // Air brake: rigging per vehicle, and s_i of Eq. (3) (lead front to vehicle centre).
  std::vector<BrakeRigging> rigging;
  std::vector<double> brake_position_m;
  AirBrakeParams air_brake;

  Route route;
  InitialConditions initial;
  SolverOptions solver;
  DrivingOptions driving;

  std::size_t n_vehicles() const { return mass_kg.size(); }
  std::size_t n_connections() const { return connections.size(); }
  double train_length_m() const;
  double total_mass_kg() const;
};

// Thrown for invalid models; `field` names the model path (e.g. "connections[3].draft.slack").
class ModelError : public std::runtime_error {
 public:
  ModelError(std::string field, const std::string& what)
      : std::runtime_error(field + ": " + what), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// Builds a train from a sequence of vehicle types and one draft gear per connection
// (indices into `gears`; empty gear_sequence: gear 0 everywhere). Fills the records
// and the derived arrays.
TrainModel AssembleTrain(const std::vector<VehicleType>& types, const std::vector<std::uint16_t>& sequence,
                         const std::vector<DraftGearParams>& gears, const std::vector<std::uint16_t>& gear_sequence,
                         Route route);
// Old form: one characteristic per connection (each connection its own library gear).
TrainModel AssembleTrain(const std::vector<VehicleType>& types, const std::vector<std::uint16_t>& sequence,
                         const std::vector<DraftGearParams>& connections, Route route);

// Recomputes the derived arrays (mass, inertia, lengths, spacing, brake-pipe
// positions, resistances, rigging, locomotives) from `vehicles`, and the connection
// constants from `connections`.
void DeriveArrays(TrainModel& m);

// Checks what the engine reads, per vehicle and per connection, in model terms
// ("vehicle 17 (C80): mass -3490 kg ..."); throws ModelError naming the element.
void Validate(const TrainModel& m);

}  // namespace haulsim
