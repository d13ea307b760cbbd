#include "app/summary.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "engine/units.h"

namespace haulsim::app {
namespace {
std::string Fmt(const char* f, double a) {
  char b[96];
  std::snprintf(b, sizeof b, f, a);
  return b;
}
}  // namespace

void PrintTripSummary(std::ostream& os, const TrainModel& m, const TripResult& r, double wall_s) {
  using namespace units;
  const TripSummary& s = r.summary;
  const EnergyLedger& e = r.energy;
  char line[256];
  os << "trip: " << TripStatusName(r.status) << " (" << r.message << ")\n";
  std::snprintf(line, sizeof line, "  vehicles %zu, mass %.0f t, length %.0f m\n", m.n_vehicles(),
                KgToTonne(m.total_mass_kg()), m.train_length_m());
  os << line;
  std::snprintf(line, sizeof line, "  trip time       %10.1f s  (%.2f h)\n", s.trip_time_s, s.trip_time_s / 3600.0);
  os << line;
  std::snprintf(line, sizeof line, "  distance        %10.3f km\n", s.distance_m / 1000.0);
  os << line;
  std::snprintf(line, sizeof line, "  max speed       %10.1f km/h   max overspeed %.1f km/h\n",
                MpsToKmh(s.max_speed_mps), MpsToKmh(std::max(0.0, s.max_overspeed_mps)));
  os << line;
  std::snprintf(line, sizeof line, "  max draft force %10.1f kN  connection %d at %.3f km, t = %.1f s\n",
                NToKn(s.max_draft_force_N), s.max_draft_connection, s.max_draft_position_m / 1000.0,
                s.max_draft_time_s);
  os << line;
  std::snprintf(line, sizeof line, "  max buff force  %10.1f kN  connection %d at %.3f km, t = %.1f s\n",
                NToKn(s.max_buff_force_N), s.max_buff_connection, s.max_buff_position_m / 1000.0,
                s.max_buff_time_s);
  os << line;
  std::snprintf(line, sizeof line, "  max |accel|     %10.3f m/s^2 (%.3f g), vehicle %d\n", s.max_abs_acceleration_mps2,
                s.max_abs_acceleration_mps2 / kGravity_mps2, s.max_acceleration_vehicle);
  os << line;
  if (s.first_brake_time_s >= 0.0) {
    std::snprintf(line, sizeof line, "  air brake       %lld application(s), first at t = %.1f s, longest signal delay %.2f s, max cylinder %.0f kPa\n",
                  static_cast<long long>(s.brake_applications), s.first_brake_time_s, s.max_brake_delay_s,
                  s.max_cylinder_pressure_Pa / 1000.0);
    os << line;
    std::snprintf(line, sizeof line, "  air applications %lld (before the final stop %lld, avoidable %lld: made with the dynamic brake below full)\n",
                  static_cast<long long>(s.air_applications), static_cast<long long>(s.applications_before_stop),
                  static_cast<long long>(s.avoidable_applications));
    os << line;
    if (s.stopping_distance_m >= 0.0) {
      std::snprintf(line, sizeof line, "  stopping distance %8.1f m (lead front, from the last application at t = %.1f s)\n",
                    s.stopping_distance_m, s.last_application_time_s);
      os << line;
    }
  }
  os << "  energy (Eqs. 7-9)             kWh   % of traction\n";
  const double ref = e.traction;
  auto row = [&](const char* name, double J) {
    const std::string pct = ref > 0.0 ? Fmt("%10.3f", 100.0 * J / ref) : std::string("         -");
    std::snprintf(line, sizeof line, "    %-22s %12.3f %s\n", name, JToKwh(J), pct.c_str());
    os << line;
  };
  row("traction", e.traction);
  row("dynamic brake", e.dynamic_brake);
  row("propulsion resistance", e.propulsion_resistance);
  row("curving resistance", e.curving_resistance);
  row("air brake", e.air_brake);
  row("gravitational (change)", e.gravitational);
  row("kinetic (change)", e.kinetic);
  row("draft gear dissipated", e.draft_gear);
  row("draft gear stored", e.draft_gear_stored);
  row("balance residual", e.balance_residual);
  const double big = e.LargestComponent();
  std::snprintf(line, sizeof line, "  balance residual: %.3g J = %.2e of the largest component\n", e.balance_residual,
                big > 0.0 ? std::abs(e.balance_residual) / big : 0.0);
  os << line;
  const double vsteps = static_cast<double>(s.steps) * static_cast<double>(m.n_vehicles());
  const bool filtered = IsRosenbrock(m.solver.scheme) && m.solver.adaptive &&
                        m.solver.error_estimate == ErrorEstimate::kFiltered;
  std::snprintf(line, sizeof line, "  solver: %s%s, step %.4g s, %lld steps, %.3f s wall, %.3g vehicle-steps/s\n",
                SchemeName(m.solver.scheme), filtered ? " (filtered error estimate)" : "", m.solver.step_s,
                static_cast<long long>(s.steps), wall_s, wall_s > 0.0 ? vsteps / wall_s : 0.0);
  os << line;
  if (s.steps > 0 && s.steps_bounded_by_event + s.steps_bounded_by_max_step + s.steps_bounded_by_velocity +
                             s.steps_bounded_by_force + s.steps_bounded_by_rate > 0) {
    const double all = static_cast<double>(s.steps);
    auto pc = [&](std::int64_t k) { return 100.0 * static_cast<double>(k) / all; };
    std::snprintf(line, sizeof line,
                  "  steps bounded by: connection force %.1f %%, connection rate %.1f %%, velocity %.1f %%, "
                  "events %.1f %%, max_step_s %.1f %%; %lld rejected (%.1f %% of the steps)\n",
                  pc(s.steps_bounded_by_force), pc(s.steps_bounded_by_rate), pc(s.steps_bounded_by_velocity),
                  pc(s.steps_bounded_by_event), pc(s.steps_bounded_by_max_step),
                  static_cast<long long>(s.rejected_steps), pc(s.rejected_steps));
    os << line;
  }
}

}  // namespace haulsim::app
