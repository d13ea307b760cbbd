#include "io/outputs.h"

#include <cmath>

namespace haulsim::io {
namespace {

using R = const TripResult&;
constexpr bool kSweep = true, kTripOnly = false;
constexpr bool kInt = true, kReal = false;

}  // namespace

const std::vector<OutputSpec>& TripScalars() {
  static const std::vector<OutputSpec> kTable = {
      // /summary: peaks over every solver step
      {"max_draft_force", "N", "/summary/max_draft_force",
       "largest tensile coupler force, any connection, any time (0 if never in tension)",
       [](R r) -> double { return r.summary.max_draft_force_N; }, kSweep, kReal},
      {"max_draft_connection", "1", "/summary/max_draft_connection", "connection of max_draft_force (-1 if none)",
       [](R r) -> double { return r.summary.max_draft_connection; }, kTripOnly, kInt},
      {"max_draft_position", "m", "/summary/max_draft_position", "route position of max_draft_force",
       [](R r) -> double { return r.summary.max_draft_position_m; }, kTripOnly, kReal},
      {"max_draft_time", "s", "/summary/max_draft_time", "time of max_draft_force",
       [](R r) -> double { return r.summary.max_draft_time_s; }, kTripOnly, kReal},
      {"max_buff_force", "N", "/summary/max_buff_force",
       "largest compressive coupler force, any connection, any time, as a positive magnitude",
       [](R r) -> double { return r.summary.max_buff_force_N; }, kSweep, kReal},
      {"max_buff_connection", "1", "/summary/max_buff_connection", "connection of max_buff_force (-1 if none)",
       [](R r) -> double { return r.summary.max_buff_connection; }, kTripOnly, kInt},
      {"max_buff_position", "m", "/summary/max_buff_position", "route position of max_buff_force",
       [](R r) -> double { return r.summary.max_buff_position_m; }, kTripOnly, kReal},
      {"max_buff_time", "s", "/summary/max_buff_time", "time of max_buff_force",
       [](R r) -> double { return r.summary.max_buff_time_s; }, kTripOnly, kReal},
      {"max_abs_acceleration", "m/s^2", "/summary/max_abs_acceleration", "largest absolute acceleration of any vehicle",
       [](R r) -> double { return r.summary.max_abs_acceleration_mps2; }, kSweep, kReal},
      {"max_acceleration_vehicle", "1", "/summary/max_acceleration_vehicle", "vehicle of max_abs_acceleration",
       [](R r) -> double { return r.summary.max_acceleration_vehicle; }, kTripOnly, kInt},
      {"trip_time", "s", "/summary/trip_time", "duration of the trip",
       [](R r) -> double { return r.summary.trip_time_s; }, kSweep, kReal},
      {"distance", "m", "/summary/distance", "distance the lead vehicle travelled",
       [](R r) -> double { return r.summary.distance_m; }, kSweep, kReal},
      {"max_speed", "m/s", "/summary/max_speed", "largest speed of any vehicle",
       [](R r) -> double { return r.summary.max_speed_mps; }, kSweep, kReal},
      {"max_overspeed", "m/s", "/summary/max_overspeed",
       "largest excess of any vehicle's speed over the limit at its centre (0 if never over)",
       [](R r) -> double { return r.summary.max_overspeed_mps; }, kSweep, kReal},
      {"steps", "1", "/summary/steps", "solver steps taken",
       [](R r) -> double { return static_cast<double>(r.summary.steps); }, kTripOnly, kInt},
      {"rejected_steps", "1", "/summary/rejected_steps",
       "adaptive solver: steps retried shorter because their local error exceeded a tolerance",
       [](R r) -> double { return static_cast<double>(r.summary.rejected_steps); }, kTripOnly, kInt},
      {"steps_bounded_by_event", "1", "/summary/steps_bounded_by_event",
       "adaptive solver: accepted steps cut short to land on a sample, driver action, schedule key or the end",
       [](R r) -> double { return static_cast<double>(r.summary.steps_bounded_by_event); }, kTripOnly, kInt},
      {"steps_bounded_by_max_step", "1", "/summary/steps_bounded_by_max_step",
       "adaptive solver: accepted steps of solver.max_step_s",
       [](R r) -> double { return static_cast<double>(r.summary.steps_bounded_by_max_step); }, kTripOnly, kInt},
      {"steps_bounded_by_velocity", "1", "/summary/steps_bounded_by_velocity",
       "adaptive solver: other accepted steps whose largest error ratio was a vehicle velocity's",
       [](R r) -> double { return static_cast<double>(r.summary.steps_bounded_by_velocity); }, kTripOnly, kInt},
      {"steps_bounded_by_force", "1", "/summary/steps_bounded_by_force",
       "adaptive solver: other accepted steps whose largest error ratio was a connection force's",
       [](R r) -> double { return static_cast<double>(r.summary.steps_bounded_by_force); }, kTripOnly, kInt},
      {"steps_bounded_by_rate", "1", "/summary/steps_bounded_by_rate",
       "adaptive solver: other accepted steps whose largest error ratio was a connection rate's",
       [](R r) -> double { return static_cast<double>(r.summary.steps_bounded_by_rate); }, kTripOnly, kInt},
      {"first_brake_time", "s", "/summary/first_brake_time",
       "time of the first automatic-brake application (-1 if none)",
       [](R r) -> double { return r.summary.first_brake_time_s; }, kTripOnly, kReal},
      {"last_application_time", "s", "/summary/last_application_time",
       "time of the last application made from the released state (-1 if none)",
       [](R r) -> double { return r.summary.last_application_time_s; }, kTripOnly, kReal},
      {"stopping_distance", "m", "/summary/stopping_distance",
       "lead-front travel from the last application to the stop (-1 if the trip did not end stopped)",
       [](R r) -> double { return r.summary.stopping_distance_m; }, kSweep, kReal},
      {"max_brake_delay", "s", "/summary/max_brake_delay",
       "largest brake signal delay of any vehicle at any application or graduation, from the command",
       [](R r) -> double { return r.summary.max_brake_delay_s; }, kSweep, kReal},
      {"max_cylinder_pressure", "Pa", "/summary/max_cylinder_pressure",
       "largest brake-cylinder pressure of any vehicle, any step",
       [](R r) -> double { return r.summary.max_cylinder_pressure_Pa; }, kSweep, kReal},
      {"brake_applications", "1", "/summary/brake_applications",
       "automatic-brake commands counted as applications (graduations included)",
       [](R r) -> double { return static_cast<double>(r.summary.brake_applications); }, kTripOnly, kInt},
      {"air_applications", "1", "/summary/air_applications",
       "new automatic-brake applications, from the released state (graduations not counted)",
       [](R r) -> double { return static_cast<double>(r.summary.air_applications); }, kTripOnly, kInt},
      {"applications_before_stop", "1", "/summary/applications_before_stop",
       "air_applications less the final stop (an application still on when the trip ends stopped)",
       [](R r) -> double { return static_cast<double>(r.summary.applications_before_stop); }, kTripOnly, kInt},
      {"avoidable_applications", "1", "/summary/avoidable_applications",
       "applications before the final stop made while the dynamic brake was not at full (locomotives with one)",
       [](R r) -> double { return static_cast<double>(r.summary.avoidable_applications); }, kTripOnly, kInt},
      // /energy: the ledger, totals over the trip
      {"traction", "J", "/energy/traction", "work done by the locomotives' traction",
       [](R r) -> double { return r.energy.traction; }, kSweep, kReal},
      {"dynamic_brake", "J", "/energy/dynamic_brake", "energy absorbed by dynamic brake",
       [](R r) -> double { return r.energy.dynamic_brake; }, kSweep, kReal},
      {"propulsion_resistance", "J", "/energy/propulsion_resistance", "energy dissipated by propulsion (Davis) resistance",
       [](R r) -> double { return r.energy.propulsion_resistance; }, kSweep, kReal},
      {"curving_resistance", "J", "/energy/curving_resistance", "energy dissipated by curving resistance",
       [](R r) -> double { return r.energy.curving_resistance; }, kSweep, kReal},
      {"air_brake", "J", "/energy/air_brake", "energy dissipated by the air brakes",
       [](R r) -> double { return r.energy.air_brake; }, kSweep, kReal},
      {"gravitational", "J", "/energy/gravitational", "change of potential energy, final minus initial",
       [](R r) -> double { return r.energy.gravitational; }, kSweep, kReal},
      {"kinetic", "J", "/energy/kinetic", "change of kinetic energy, final minus initial",
       [](R r) -> double { return r.energy.kinetic; }, kSweep, kReal},
      {"draft_gear", "J", "/energy/draft_gear", "energy dissipated by the draft gears",
       [](R r) -> double { return r.energy.draft_gear; }, kSweep, kReal},
      {"draft_gear_stored", "J", "/energy/draft_gear_stored",
       "change of elastic energy held in the draft gears, final minus initial",
       [](R r) -> double { return r.energy.draft_gear_stored; }, kTripOnly, kReal},
      {"balance_residual", "J", "/energy/balance_residual",
       "traction minus every other term of the ledger: its integration error",
       [](R r) -> double { return r.energy.balance_residual; }, kSweep, kReal},
  };
  return kTable;
}

const std::vector<const OutputSpec*>& SweepOutputs() {
  static const std::vector<const OutputSpec*> kSweepOutputs = [] {
    std::vector<const OutputSpec*> out;
    for (const OutputSpec& o : TripScalars())
      if (o.sweep) out.push_back(&o);
    return out;
  }();
  return kSweepOutputs;
}

const OutputSpec* FindSweepOutput(std::string_view name) {
  for (const OutputSpec* o : SweepOutputs())
    if (name == o->name) return o;
  return nullptr;
}

std::string SweepOutputNames() {
  std::string names;
  for (const OutputSpec* o : SweepOutputs()) names += (names.empty() ? "" : ", ") + std::string(o->name);
  return names;
}

double OutputValue(const TripResult& r, std::string_view name) {
  const OutputSpec* o = FindSweepOutput(name);
  return o ? o->value(r) : NAN;
}

}  // namespace haulsim::io
