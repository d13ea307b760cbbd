#include "engine/train_model.h"

#include <cmath>
#include <numeric>
#include <sstream>

#include "engine/units.h"

namespace haulsim {

const char* SchemeName(IntegrationScheme s) {
  switch (s) {
    case IntegrationScheme::kRosenbrock2: return "rosenbrock2";
    case IntegrationScheme::kRosenbrock2Midpoint: return "rosenbrock2_midpoint";
    case IntegrationScheme::kRungeKutta4: return "rk4";
    case IntegrationScheme::kSymplecticEuler: return "symplectic_euler";
  }
  return "?";
}

const char* ErrorEstimateName(ErrorEstimate e) {
  switch (e) {
    case ErrorEstimate::kPlain: return "plain";
    case ErrorEstimate::kFiltered: return "filtered";
  }
  return "?";
}

double TrainModel::train_length_m() const { return std::accumulate(length_m.begin(), length_m.end(), 0.0); }
double TrainModel::total_mass_kg() const { return std::accumulate(mass_kg.begin(), mass_kg.end(), 0.0); }

TrainModel AssembleTrain(const std::vector<VehicleType>& types, const std::vector<std::uint16_t>& sequence,
                         const std::vector<DraftGearParams>& gears, const std::vector<std::uint16_t>& gear_sequence,
                         Route route) {
  TrainModel m;
  m.types = types;
  m.gears = gears;
  for (std::size_t g = 0; g < gears.size(); ++g) m.gear_names.push_back("gear " + std::to_string(g));
  for (std::uint16_t t : sequence) {
    m.type_index.push_back(t);
    m.vehicles.push_back(types.at(t));
  }
  const std::size_t nc = sequence.empty() ? 0 : sequence.size() - 1;
  for (std::size_t i = 0; i < nc; ++i) {
    const std::uint16_t g = gear_sequence.empty() ? 0 : gear_sequence.at(i);
    m.gear_index.push_back(g);
    m.connections.push_back(gears.at(g));
  }
  m.route = std::move(route);
  DeriveArrays(m);
  return m;
}

TrainModel AssembleTrain(const std::vector<VehicleType>& types, const std::vector<std::uint16_t>& sequence,
                         const std::vector<DraftGearParams>& connections, Route route) {
  std::vector<std::uint16_t> gear_sequence(connections.size());
  for (std::size_t i = 0; i < connections.size(); ++i) gear_sequence[i] = static_cast<std::uint16_t>(i);
  if (connections.empty() && sequence.size() > 1) {
    // no characteristic given: the default gear everywhere
    return AssembleTrain(types, sequence, std::vector<DraftGearParams>(1), {}, std::move(route));
  }
  return AssembleTrain(types, sequence, connections, gear_sequence, std::move(route));
}

void DeriveArrays(TrainModel& m) {
  const std::size_t n = m.vehicles.size();
  m.mass_kg.resize(n);
  m.inertia_kg.resize(n);
  m.length_m.resize(n);
  m.starting_resistance_ratio.resize(n);
  m.davis.resize(n);
  m.rigging.resize(n);
  m.vehicle_constants.resize(n);
  m.loco_index.assign(n, -1);
  m.locos.clear();
  m.loco_vehicle.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const VehicleType& vt = m.vehicles[i];
    m.mass_kg[i] = vt.mass_kg;
    m.inertia_kg[i] = vt.mass_kg * (1.0 + vt.rotating_mass_fraction);
    m.length_m[i] = vt.length_m;
    m.rigging[i] = vt.brake;
    m.starting_resistance_ratio[i] = vt.starting_resistance_ratio;
    m.davis[i] = vt.davis;
    VehicleConstants& k = m.vehicle_constants[i];
    k.resistance = DeriveResistance(vt.davis, vt.mass_kg);
    k.hold_N = vt.starting_resistance_ratio * vt.mass_kg * units::kGravity_mps2;
    k.inv_inertia_per_kg = 1.0 / m.inertia_kg[i];
    if (vt.kind == VehicleKind::kLocomotive) {
      m.loco_index[i] = static_cast<int>(m.locos.size());
      m.locos.push_back(vt.loco);
      m.loco_vehicle.push_back(static_cast<int>(i));
    }
  }
  m.spacing_m.resize(n > 0 ? n - 1 : 0);
  for (std::size_t i = 0; i + 1 < n; ++i) m.spacing_m[i] = 0.5 * (m.length_m[i] + m.length_m[i + 1]);
  m.brake_position_m = BrakePipePositions(m.length_m);
  m.connection_constants.resize(m.connections.size());
  for (std::size_t i = 0; i < m.connections.size(); ++i) m.connection_constants[i] = DeriveConnection(m.connections[i]);
  m.connection_batch = DeriveConnectionBatch(m.connection_constants);
  VehicleBatch& vb = m.vehicle_batch;
  vb = VehicleBatch{};
  for (const VehicleConstants& k : m.vehicle_constants) {
    vb.mass_kg.push_back(k.resistance.mass_kg);
    vb.davis_a.push_back(k.resistance.davis.a_N_per_kN);
    vb.davis_b.push_back(k.resistance.davis.b_N_per_kN_per_kmh);
    vb.davis_c.push_back(k.resistance.davis.c_N_per_kN_per_kmh2);
    vb.hold_N.push_back(k.hold_N);
    vb.inv_inertia_per_kg.push_back(k.inv_inertia_per_kg);
    vb.minus_weight_N.push_back(k.resistance.minus_weight_N);
  }
  for (const BrakeRigging& r : m.rigging) {
    vb.piston_area_m2.push_back(r.piston_area_m2);
    vb.rigging_ratio.push_back(r.rigging_ratio);
    vb.rigging_efficiency.push_back(r.efficiency);
    vb.shoes.push_back(r.shoes);
    vb.shoe_a.push_back(r.friction.a);
    vb.shoe_p.push_back(r.friction.p);
    vb.shoe_b.push_back(r.friction.b);
    vb.shoe_c.push_back(r.friction.c);
    vb.shoe_d.push_back(r.friction.d);
    vb.shoe_e.push_back(r.friction.e);
  }
}

namespace {

// "vehicle 17 (C80)"
std::string VehicleName(const TrainModel& m, std::size_t i) {
  std::string s = "vehicle " + std::to_string(i);
  if (i < m.vehicles.size() && !m.vehicles[i].name.empty()) s += " (" + m.vehicles[i].name + ")";
  return s;
}

std::string ConnectionName(const TrainModel& m, std::size_t i) {
  std::string s = "connection " + std::to_string(i);
  if (i < m.gear_index.size() && m.gear_index[i] < m.gear_names.size())
    s += " (" + m.gear_names[m.gear_index[i]] + ")";
  return s;
}

// What the equations need of one vehicle's parameters; "" when usable.
std::string CheckVehicle(const VehicleType& t) {
  std::ostringstream os;
  if (!(t.mass_kg > 0.0 && std::isfinite(t.mass_kg))) os << "mass " << t.mass_kg << " kg must be > 0";
  else if (!(t.length_m > 0.0 && std::isfinite(t.length_m))) os << "length " << t.length_m << " m must be > 0";
  else if (!(t.rotating_mass_fraction >= 0.0 && t.rotating_mass_fraction < 1.0))
    os << "rotating-mass fraction " << t.rotating_mass_fraction << " must be in [0, 1)";
  else if (!(t.starting_resistance_ratio >= 0.0)) os << "starting resistance " << t.starting_resistance_ratio << " must be >= 0";
  else if (!(t.davis.a_N_per_kN >= 0.0 && t.davis.b_N_per_kN_per_kmh >= 0.0 && t.davis.c_N_per_kN_per_kmh2 >= 0.0))
    os << "Davis coefficients (" << t.davis.a_N_per_kN << ", " << t.davis.b_N_per_kN_per_kmh << ", "
       << t.davis.c_N_per_kN_per_kmh2 << ") must be >= 0";
  else if (!(t.brake.piston_area_m2 > 0.0 && t.brake.rigging_ratio > 0.0 && t.brake.efficiency > 0.0 &&
             t.brake.efficiency <= 1.0 && t.brake.shoes > 0))
    os << "brake rigging: piston area, rigging ratio and shoe count must be > 0 and efficiency in (0, 1]";
  if (os.tellp() > 0) return os.str();
  if (t.kind == VehicleKind::kLocomotive) {
    std::string e = ValidateEnvelope(t.loco.traction);
    if (!e.empty()) return "traction: " + e;
    e = ValidateEnvelope(t.loco.dynamic_brake);
    if (!e.empty()) return "dynamic brake: " + e;
    if (!(t.loco.adhesion_coefficient > 0.0 && t.loco.adhesion_coefficient <= 1.0))
      os << "adhesion coefficient " << t.loco.adhesion_coefficient << " must be in (0, 1]";
    else if (!(t.loco.notches >= 0))
      os << "notches " << t.loco.notches << " must be >= 0";
  }
  return os.str();
}

// The connection constants were derived from this record (the values they copy agree).
bool SameRecord(const ConnectionConstants& c, const DraftGearParams& p) {
  auto same = [](const SideConstants& k, const GearSide& s) {
    return k.slack_m == s.slack_m && k.engagement_m == s.engagement_m && k.travel_m == s.travel_m &&
           k.preload_N == s.preload_N && k.spring_force_full_N == s.spring_force_full_N &&
           k.spring_exponent == s.spring_exponent && k.limiting_stiffness_N_per_m == s.limiting_stiffness_N_per_m &&
           k.tan_wedge_angle == s.tan_wedge_angle && k.mu_kinetic == s.mu_kinetic &&
           k.mu_drop == s.mu_static - s.mu_kinetic && k.stribeck_velocity_mps == s.stribeck_velocity_mps;
  };
  return c.model == p.model && c.smoothing == p.smoothing && c.smoothing_shape == p.smoothing_shape &&
         c.smoothing_velocity_mps == p.smoothing_velocity_mps &&
         same(c.draft, p.draft) && same(c.buff, p.buff);
}

}  // namespace

void Validate(const TrainModel& m) {
  const std::size_t n = m.n_vehicles();
  if (n == 0) throw ModelError("consist", "the train has no vehicles");
  if (m.vehicles.size() != n || m.type_index.size() != n)
    throw ModelError("vehicles", "the vehicle records and the derived arrays differ in size (DeriveArrays not run?)");
  if (m.connections.size() + 1 != n)
    throw ModelError("connections", "expected one connection per pair of adjacent vehicles");
  if (m.spacing_m.size() != m.connections.size())
    throw ModelError("connections", "spacing does not match the connections (DeriveArrays not run?)");
  if (m.connection_constants.size() != m.connections.size() || m.connection_batch.size() != m.connections.size() ||
      m.vehicle_constants.size() != n || m.vehicle_batch.mass_kg.size() != n ||
      m.vehicle_batch.minus_weight_N.size() != n || m.vehicle_batch.shoe_e.size() != n)
    throw ModelError("connections", "the derived constants do not match the records (DeriveArrays not run?)");
  // the library types, then every vehicle as the engine reads it
  for (const VehicleType& t : m.types)
    if (const std::string e = CheckVehicle(t); !e.empty()) throw ModelError("vehicle type " + t.name, e);
  for (std::size_t i = 0; i < n; ++i) {
    if (const std::string e = CheckVehicle(m.vehicles[i]); !e.empty()) throw ModelError(VehicleName(m, i), e);
    if (!(m.mass_kg[i] == m.vehicles[i].mass_kg && m.length_m[i] == m.vehicles[i].length_m &&
          m.inertia_kg[i] >= m.mass_kg[i] &&
          m.vehicle_constants[i].resistance.mass_kg == m.vehicles[i].mass_kg))
      throw ModelError(VehicleName(m, i), "the derived arrays do not match the vehicle record (DeriveArrays not run?)");
  }
  for (std::size_t g = 0; g < m.gears.size(); ++g) {
    const std::string e = ValidateDraftGear(m.gears[g]);
    if (!e.empty()) throw ModelError("draft gear " + (g < m.gear_names.size() ? m.gear_names[g] : std::to_string(g)), e);
  }
  for (std::size_t i = 0; i < m.connections.size(); ++i) {
    const std::string e = ValidateDraftGear(m.connections[i]);
    if (!e.empty()) throw ModelError(ConnectionName(m, i), e);
    if (!SameRecord(m.connection_constants[i], m.connections[i]))
      throw ModelError(ConnectionName(m, i), "the derived constants do not match the record (DeriveArrays not run?)");
  }
  if (const std::string ab = ValidateAirBrake(m.air_brake, n); !ab.empty()) throw ModelError("air brake", ab);
  if (m.driving.mode == DrivingMode::kSchedule) {
    const auto& vals = m.driving.schedule.values();
    for (std::size_t k = 0; k < vals.size(); ++k)
      if (const std::string e = ValidateBrakeCommand(m.air_brake.curves, vals[k].brake); !e.empty())
        throw ModelError("control schedule", "entry " + std::to_string(k + 1) + ": " + e);
  }
  const std::string re = m.route.Validate();
  if (!re.empty()) throw ModelError("route", re);
  const SolverOptions& s = m.solver;
  if (!(s.step_s > 0.0 && s.step_s <= 0.1))
    throw ModelError("solver", "step " + std::to_string(s.step_s) + " s must be in (0, 0.1] s");
  if (!(s.max_step_s > 0.0 && s.max_step_s <= 10.0))
    throw ModelError("solver", "the largest step " + std::to_string(s.max_step_s) + " s must be in (0, 10] s");
  if (!(s.rest_speed_mps >= 0.0 && s.rest_speed_mps <= 0.1))
    throw ModelError("solver", "the rest speed " + std::to_string(s.rest_speed_mps) + " m/s must be in [0, 0.1] m/s");
  if (!(s.tolerance_mps > 0.0 && s.force_tolerance_N > 0.0 && s.relative_tolerance >= 0.0))
    throw ModelError("solver", "the tolerances must be > 0 (relative: >= 0)");
  if (!(s.output_interval_s >= s.step_s))
    throw ModelError("solver", "the output interval must be at least the step");
  if (!(s.min_step_s > 0.0 && s.min_step_s <= s.step_s))
    throw ModelError("solver", "the smallest step must be in (0, step]");
  if (!(s.max_time_s > 0.0)) throw ModelError("solver", "the time limit must be > 0");
  if (m.initial.speed_mps.size() != n)
    throw ModelError("initial state", "needs one speed per vehicle");
  if (m.driving.mode == DrivingMode::kSchedule) {
    if (m.driving.schedule.empty()) throw ModelError("control schedule", "is empty");
    const std::string se = m.driving.schedule.Validate();
    if (!se.empty()) throw ModelError("control schedule", se);
  }
  const AutoDriverParams& d = m.driving.driver;
  if (!(d.planning_deceleration_mps2 > 0.0))
    throw ModelError("automatic driver", "the planning deceleration must be > 0");
  if (!(d.brake_capability_fraction > 0.0 && d.brake_capability_fraction <= 1.0))
    throw ModelError("automatic driver", "the brake capability fraction must be in (0, 1]");
  if (!(d.anticipation_s >= 0.0)) throw ModelError("automatic driver", "the anticipation time must be >= 0");
  if (!(d.handle_rate_per_s > 0.0)) throw ModelError("automatic driver", "the handle rate must be > 0");
  if (!(d.control_interval_s >= s.step_s))
    throw ModelError("automatic driver", "the control interval must be at least the solver step");
}

}  // namespace haulsim
