#include "io/parameters.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "io/input_error.h"

namespace haulsim::io {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

const Conversion kOne{1.0, 1.0};
const Conversion kKilo{1000.0, 1.0};     // kN -> N, kPa -> Pa, kW -> W, t -> kg
const Conversion kMilli{1.0, 1000.0};    // mm -> m, N/kN -> N/N
const Conversion kKmh{1.0, 3.6};         // km/h -> m/s
const Conversion kDeg{kPi, 180.0};       // deg -> rad
const Conversion kMega{1e6, 1.0};        // MN/m -> N/m

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// range helpers: closed [a, b], open ends marked
struct R {
  double lo, hi;
  bool lo_open = false, hi_open = false;
};
R Closed(double a, double b) { return {a, b, false, false}; }
R OpenLo(double a, double b) { return {a, b, true, false}; }
R Open(double a, double b) { return {a, b, true, true}; }

class TableBuilder {
 public:
  std::vector<Binding> out;

  Binding& Add(std::string section, std::string key, std::string unit, std::string si_unit, Conversion c, R r,
               std::optional<double> def, std::string desc) {
    Binding b;
    b.section = std::move(section);
    b.key = std::move(key);
    b.unit = std::move(unit);
    b.si_unit = std::move(si_unit);
    b.conversion = c;
    b.lo = r.lo;
    b.hi = r.hi;
    b.lo_open = r.lo_open;
    b.hi_open = r.hi_open;
    b.default_value = def;
    b.description = std::move(desc);
    out.push_back(std::move(b));
    return out.back();
  }

  // a train value
  void Train(std::string section, std::string key, std::string unit, std::string si_unit, Conversion c, R r,
             std::optional<double> def, std::string desc, std::function<void(TrainModel&, double)> set,
             std::function<double(const TrainModel&)> get, std::string rule = {}) {
    Binding& b = Add(std::move(section), std::move(key), std::move(unit), std::move(si_unit), c, r, def, std::move(desc));
    b.owner = Owner::kTrain;
    b.scopes = kScopeTrain;
    b.set_train = std::move(set);
    b.get_train = std::move(get);
    b.rule = std::move(rule);
  }

  Binding& Vehicle(std::string key, std::string unit, std::string si_unit, Conversion c, R r,
                   std::optional<double> def, std::string desc, std::function<void(VehicleType&, double)> set,
                   std::function<double(const VehicleType&)> get) {
    Binding& b = Add("vehicle_types", std::move(key), std::move(unit), std::move(si_unit), c, r, def, std::move(desc));
    b.owner = Owner::kVehicle;
    b.scopes = kScopeType | kScopeVehicle;
    b.set_vehicle = std::move(set);
    b.get_vehicle = std::move(get);
    return b;
  }

  Binding& Gear(std::string key, std::string unit, std::string si_unit, Conversion c, R r, std::optional<double> def,
                std::string desc, std::function<void(DraftGearParams&, double)> set,
                std::function<double(const DraftGearParams&)> get) {
    Binding& b = Add("draft_gears", std::move(key), std::move(unit), std::move(si_unit), c, r, def, std::move(desc));
    b.owner = Owner::kConnection;
    b.scopes = kScopeType | kScopeConnection;
    b.set_gear = std::move(set);
    b.get_gear = std::move(get);
    return b;
  }
};

// Member access shorthands.
#define HS_TRAIN(field) [](TrainModel& m, double v) { m.field = v; }, [](const TrainModel& m) { return m.field; }
#define HS_VEH(field) [](VehicleType& vt, double v) { vt.field = v; }, [](const VehicleType& vt) { return vt.field; }

void AddVehicleBindings(TableBuilder& t) {
  t.Vehicle("mass_t", "t", "kg", kKilo, OpenLo(0, 1000), std::nullopt, "vehicle mass (loaded)",
            HS_VEH(mass_kg));
  t.Vehicle("length_m", "m", "m", kOne, OpenLo(0, 100), std::nullopt,
            "length over the couplers; adjacent centres are the mean of the two lengths apart",
            HS_VEH(length_m));
  t.Vehicle("rotating_mass_fraction", "", "1", kOne, R{0, 1, false, true}, 0.0,
            "rotating-mass allowance: inertia = mass (1 + fraction)", HS_VEH(rotating_mass_fraction));
  t.Vehicle("davis_a_N_per_kN", "N/kN", "N/kN", kOne, Closed(0, 50), 0.92,
            "Davis resistance w0 = a + b v + c v^2 (v in km/h): a", HS_VEH(davis.a_N_per_kN))
      .default_locomotive = 1.20;
  t.Vehicle("davis_b_N_per_kN_per_kmh", "N/kN per km/h", "N/kN per km/h", kOne, Closed(0, 1), 0.0048,
            "Davis resistance: b", HS_VEH(davis.b_N_per_kN_per_kmh))
      .default_locomotive = 0.0065;
  t.Vehicle("davis_c_N_per_kN_per_kmh2", "N/kN per (km/h)^2", "N/kN per (km/h)^2", kOne, Closed(0, 0.1), 0.000125,
            "Davis resistance: c", HS_VEH(davis.c_N_per_kN_per_kmh2))
      .default_locomotive = 0.000279;
  t.Vehicle("starting_resistance_N_per_kN", "N/kN", "N/N", kMilli, Closed(0, 50), 3.5,
            "starting resistance: the force per weight that holds a vehicle at rest",
            HS_VEH(starting_resistance_ratio))
      .default_locomotive = 5.0;
  t.Vehicle("brake.cylinder_diameter_mm", "mm", "m", kMilli, OpenLo(0, 1000), 254.0, "brake cylinder diameter",
            [](VehicleType& v, double d) { v.brake.piston_area_m2 = kPi * 0.25 * d * d; },
            [](const VehicleType& v) { return std::sqrt(v.brake.piston_area_m2 / (kPi * 0.25)); });
  t.Vehicle("brake.rigging_ratio", "", "1", kOne, OpenLo(0, 50), 8.0, "brake rigging (leverage) ratio",
            HS_VEH(brake.rigging_ratio))
      .default_locomotive = 6.0;
  t.Vehicle("brake.rigging_efficiency", "", "1", kOne, OpenLo(0, 1), 0.9, "brake rigging efficiency",
            HS_VEH(brake.efficiency));
  t.Vehicle("brake.shoes", "", "1", kOne, Closed(1, 64), 8.0, "number of brake shoes (the force per shoe enters the friction law)",
            [](VehicleType& v, double n) { v.brake.shoes = static_cast<int>(n); },
            [](const VehicleType& v) { return static_cast<double>(v.brake.shoes); })
      .integer = true;
  for (const char* env : {"traction", "dynamic_brake"}) {
    const bool tr = std::string(env) == "traction";
    auto side = [tr](VehicleType& v) -> ForceEnvelope& { return tr ? v.loco.traction : v.loco.dynamic_brake; };
    auto cside = [tr](const VehicleType& v) -> const ForceEnvelope& { return tr ? v.loco.traction : v.loco.dynamic_brake; };
    const std::string what = tr ? "traction" : "dynamic brake";
    t.Vehicle(std::string(env) + ".max_force_kN", "kN", "N", kKilo, Closed(0, 5000), tr ? 380.0 : 230.0,
              what + ": force at full handle up to the power limit",
              [side](VehicleType& v, double x) { side(v).max_force_N = x; },
              [cside](const VehicleType& v) { return cside(v).max_force_N; })
        .locomotive_only = true;
    t.Vehicle(std::string(env) + ".max_power_kW", "kW", "W", kKilo, Closed(0, 50000), tr ? 4800.0 : 4790.0,
              what + ": power limit at full handle (0: none)",
              [side](VehicleType& v, double x) { side(v).max_power_W = x; },
              [cside](const VehicleType& v) { return cside(v).max_power_W; })
        .locomotive_only = true;
    t.Vehicle(std::string(env) + ".fade_speed_kmh", "km/h", "m/s", kKmh, Closed(0, 100), tr ? 0.0 : 10.0,
              what + ": below this speed the force fades linearly to zero",
              [side](VehicleType& v, double x) { side(v).fade_speed_mps = x; },
              [cside](const VehicleType& v) { return cside(v).fade_speed_mps; })
        .locomotive_only = true;
  }
  t.Vehicle("adhesion_coefficient", "", "1", kOne, OpenLo(0, 1), 0.40,
            "adhesion limit: traction and dynamic brake are capped at this times the weight", HS_VEH(loco.adhesion_coefficient))
      .locomotive_only = true;
  {
    Binding& b = t.Vehicle("notches", "", "1", kOne, Closed(0, 100), 0.0,
                           "handle notches (0: continuous); commands snap to k / notches",
                           [](VehicleType& v, double n) { v.loco.notches = static_cast<int>(n); },
                           [](const VehicleType& v) { return static_cast<double>(v.loco.notches); });
    b.locomotive_only = true;
    b.integer = true;
  }
}

void AddGearBindings(TableBuilder& t) {
  t.Gear("smoothing_velocity_mps", "m/s", "m/s", kOne, OpenLo(0, 1), 0.01,
         "v0: width of the loading/unloading switch band (Fig. 4 of [Wu2014])", [](DraftGearParams& g, double v) {
           g.smoothing_velocity_mps = v;
         },
         [](const DraftGearParams& g) { return g.smoothing_velocity_mps; });
  t.Gear("slack_mm", "mm", "m", kMilli, Closed(0, 200), 9.8, "total free slack of the connection (coupler and gears)",
         [](DraftGearParams& g, double v) {
           g.slack_m = v;
           SplitSlack(g);
         },
         [](const DraftGearParams& g) { return g.slack_m; });
  t.Gear("slack_draft_fraction", "", "1", kOne, Closed(0, 1), 0.5, "share of the slack on the draft side",
         [](DraftGearParams& g, double v) {
           g.slack_draft_fraction = v;
           SplitSlack(g);
         },
         [](const DraftGearParams& g) { return g.slack_draft_fraction; });
  for (const char* side_name : {"draft", "buff"}) {
    const bool draft = std::string(side_name) == "draft";
    const std::string p = std::string(side_name) + ".";
    const std::string on = std::string(" (") + side_name + " side)";
    using Set = std::function<void(GearSide&, double)>;
    using Get = std::function<double(const GearSide&)>;
    auto add = [&](const std::string& key, const std::string& unit, const std::string& si, Conversion c, R r, double def,
                   const std::string& desc, Set set, Get get, bool wedge, const std::string& rule = {}) {
      Binding& b = t.Gear(
          p + key, unit, si, c, r, def, desc + on,
          [draft, set](DraftGearParams& g, double v) { set(draft ? g.draft : g.buff, v); },
          [draft, get](const DraftGearParams& g) { return get(draft ? g.draft : g.buff); });
      b.wedge_spring_only = wedge;
      b.rule = rule;
    };
    add("limiting_stiffness_MN_per_m", "MN/m", "N/m", kMega, OpenLo(0, 1e4), 100.0,
        "stiffness once the gears are solid (coupler and car body)",
        [](GearSide& s, double v) { s.limiting_stiffness_N_per_m = v; },
        [](const GearSide& s) { return s.limiting_stiffness_N_per_m; }, false);
    add("preload_kN", "kN", "N", kKilo, Closed(0, 5000), 200.0, "spring force at engagement (preload)",
        [](GearSide& s, double v) { s.preload_N = v; }, [](const GearSide& s) { return s.preload_N; }, true);
    add("engagement_mm", "mm", "m", kMilli, OpenLo(0, 50), 2.0, "travel over which the preload step is smoothed",
        [](GearSide& s, double v) { s.engagement_m = v; }, [](const GearSide& s) { return s.engagement_m; }, true);
    add("travel_mm", "mm", "m", kMilli, OpenLo(0, 1000), 166.0, "gear travel of the connection (two gears in series)",
        [](GearSide& s, double v) { s.travel_m = v; }, [](const GearSide& s) { return s.travel_m; }, true);
    add("spring_force_full_kN", "kN", "N", kKilo, Closed(0, 20000), 934.0, "spring force F_s at full travel",
        [](GearSide& s, double v) { s.spring_force_full_N = v; }, [](const GearSide& s) { return s.spring_force_full_N; },
        true);
    add("spring_exponent", "", "1", kOne, Closed(1, 10), 2.0,
        "exponent n of the power-law spring from the preload (end of engagement) to the full-travel force", [](GearSide& s, double v) { s.spring_exponent = v; },
        [](const GearSide& s) { return s.spring_exponent; }, true);
    add("wedge_angle_deg", "deg", "rad", kDeg, Open(0, 90), 30.0, "wedge angle theta of Eq. (1) (only tan(theta) enters)",
        [](GearSide& s, double v) { s.tan_wedge_angle = std::tan(v); },
        [](const GearSide& s) { return std::atan(s.tan_wedge_angle); }, true,
        "tan(wedge_angle_deg) > mu_static and mu_kinetic");
    add("mu_static", "", "1", kOne, Closed(0, 2), 0.36, "wedge friction at rest, mu(v) = mu_k + (mu_s - mu_k) exp(-|v| / v_s)",
        [](GearSide& s, double v) { s.mu_static = v; }, [](const GearSide& s) { return s.mu_static; }, true,
        "< tan(wedge_angle_deg)");
    add("mu_kinetic", "", "1", kOne, Closed(0, 2), 0.34, "wedge friction when sliding fast",
        [](GearSide& s, double v) { s.mu_kinetic = v; }, [](const GearSide& s) { return s.mu_kinetic; }, true,
        "< tan(wedge_angle_deg)");
    add("stribeck_velocity_mps", "m/s", "m/s", kOne, OpenLo(0, 10), 0.05, "v_s of the friction law",
        [](GearSide& s, double v) { s.stribeck_velocity_mps = v; },
        [](const GearSide& s) { return s.stribeck_velocity_mps; }, true);
  }
}

void AddAirBrakeBindings(TableBuilder& t) {
  const std::string s = "air_brake";
  const std::string le_pipe = "<= brake_pipe_pressure_kPa";
  t.Train(s, "brake_pipe_pressure_kPa", "kPa", "Pa", kKilo, OpenLo(0, 2000), 600.0, "brake-pipe pressure when charged",
          HS_TRAIN(air_brake.curves.brake_pipe_pressure_Pa));
  t.Train(s, "min_service_reduction_kPa", "kPa", "Pa", kKilo, OpenLo(0, 2000), 50.0, "minimum service reduction",
          HS_TRAIN(air_brake.curves.min_service_reduction_Pa), "<= full_service_reduction_kPa");
  t.Train(s, "full_service_reduction_kPa", "kPa", "Pa", kKilo, Closed(0, 2000), 170.0, "full service reduction",
          HS_TRAIN(air_brake.curves.full_service_reduction_Pa), le_pipe);
  t.Train(s, "f1_scale", "", "1", kOne, OpenLo(0, 100), 1.0, "factor on f1, the service propagation speed (Eq. (2))",
          HS_TRAIN(air_brake.curves.f1_scale));
  t.Train(s, "f2_scale", "", "1", kOne, OpenLo(0, 100), 1.0, "factor on f2, the maximum cylinder pressure (Eq. (4))",
          HS_TRAIN(air_brake.curves.f2_scale));
  t.Train(s, "f3_scale", "", "1", kOne, OpenLo(0, 100), 1.0, "factor on b0 of f3, the charging rate (Eq. (5))",
          HS_TRAIN(air_brake.curves.f3_scale));
  t.Train(s, "f3_distance_factor_per_vehicle", "per vehicle", "per vehicle", kOne, Closed(0, 10), 0.004,
          "b1 of f3 = b0 / (1 + b1 k), k vehicles to the nearest source (Eq. (5))",
          HS_TRAIN(air_brake.curves.charging_distance_factor));
  t.Train(s, "dp_gamma", "", "1", kOne, OpenLo(0, 10), 1.0, "gamma of Eq. (5) for trains with more than one source",
          HS_TRAIN(air_brake.curves.dp_gamma));
  t.Train(s, "emergency_propagation_speed_mps", "m/s", "m/s", kOne, OpenLo(0, 1000), 250.0, "emergency wave speed",
          HS_TRAIN(air_brake.curves.emergency_propagation_speed_mps));
  t.Train(s, "emergency_max_pressure_kPa", "kPa", "Pa", kKilo, OpenLo(0, 2000), 450.0, "emergency cylinder pressure",
          HS_TRAIN(air_brake.curves.emergency_max_pressure_Pa), le_pipe);
  t.Train(s, "emergency_first_stage_kPa", "kPa", "Pa", kKilo, Closed(0, 2000), 130.0,
          "pressure of the fast first stage of an emergency", HS_TRAIN(air_brake.curves.emergency_first_stage_Pa),
          "<= emergency_max_pressure_kPa");
  t.Train(s, "emergency_first_stage_rate_per_s", "1/s", "1/s", kOne, OpenLo(0, 100), 4.0, "rate of the first stage",
          HS_TRAIN(air_brake.curves.emergency_first_stage_rate_per_s));
  t.Train(s, "emergency_first_stage_time_s", "s", "s", kOne, Closed(0, 60), 1.5,
          "from the wave's arrival, time until the slower second stage", HS_TRAIN(air_brake.curves.emergency_first_stage_time_s));
  t.Train(s, "emergency_rate_per_s", "1/s", "1/s", kOne, OpenLo(0, 100), 0.20, "rate of the second stage",
          HS_TRAIN(air_brake.curves.emergency_rate_per_s));
  t.Train(s, "release_propagation_speed_mps", "m/s", "m/s", kOne, OpenLo(0, 1000), 180.0, "release wave speed",
          HS_TRAIN(air_brake.curves.release_propagation_speed_mps));
  t.Train(s, "release_rate_per_s", "1/s", "1/s", kOne, OpenLo(0, 100), 0.12, "release rate b_rel (divided by 1 + b1 k)",
          HS_TRAIN(air_brake.curves.release_rate_per_s));
  t.Train(s, "independent_max_pressure_kPa", "kPa", "Pa", kKilo, Closed(0, 2000), 300.0,
          "locomotive independent brake: cylinder pressure at full handle", HS_TRAIN(air_brake.curves.independent_max_pressure_Pa),
          le_pipe);
  t.Train(s, "independent_rate_per_s", "1/s", "1/s", kOne, OpenLo(0, 100), 0.5, "independent brake rate",
          HS_TRAIN(air_brake.curves.independent_rate_per_s));
  t.Train(s, "dp_delay_s", "s", "s", kOne, Closed(0, 60), 1.0, "radio delay of the remote locomotives (sources = \"dp\")",
          [](TrainModel& m, double v) {
            m.air_brake.dp_delay_s = v;
            SetSourceDelays(m.air_brake);
          },
          [](const TrainModel& m) { return m.air_brake.dp_delay_s; });
  t.Train(s, "eot_delay_s", "s", "s", kOne, Closed(0, 60), 1.5, "delay of the end-of-train device (eot = true)",
          [](TrainModel& m, double v) {
            m.air_brake.eot_delay_s = v;
            SetSourceDelays(m.air_brake);
          },
          [](const TrainModel& m) { return m.air_brake.eot_delay_s; });
}

void AddInitialBindings(TableBuilder& t) {
  t.Train("initial", "speed_kmh", "km/h", "m/s", kKmh, Closed(-200, 200), 0.0,
          "initial speed of every vehicle (vehicle_speeds_kmh sets them one by one)",
          [](TrainModel& m, double v) { m.initial.speed_mps.assign(m.n_vehicles(), v); },
          [](const TrainModel& m) { return m.initial.speed_mps.empty() ? 0.0 : m.initial.speed_mps[0]; });
  t.Train("initial", "front_position_m", "m", "m", kOne, Closed(-1e9, 1e9), std::nullopt,
          "route position of the lead's front at the start",
          HS_TRAIN(initial.front_position_m), "within the route");
  t.out.back().default_text = "route start + train length";
}

void AddDriverBindings(TableBuilder& t) {
  const std::string s = "driving.auto";
  t.Train(s, "speed_margin_kmh", "km/h", "m/s", kKmh, Closed(0, 100), 5.0, "aim this far below the speed limit",
          HS_TRAIN(driving.driver.speed_margin_mps));
  t.Train(s, "planning_deceleration_mps2", "m/s^2", "m/s^2", kOne, OpenLo(0, 2), 0.05,
          "deceleration of the braking curves to lower limits ahead", HS_TRAIN(driving.driver.planning_deceleration_mps2));
  t.Train(s, "brake_capability_fraction", "1", "1", kOne, OpenLo(0, 1), 0.8,
          "fraction of the dynamic brake's force the braking curves count on",
          HS_TRAIN(driving.driver.brake_capability_fraction));
  t.Train(s, "anticipation_s", "s", "s", kOne, Closed(0, 600), 20.0,
          "the feed-forward brakes for the grade this far ahead",
          HS_TRAIN(driving.driver.anticipation_s));
  t.Train(s, "gain_per_mps", "per m/s", "per m/s", kOne, Closed(0, 100), 0.5, "handle fraction per m/s of speed error",
          HS_TRAIN(driving.driver.gain_per_mps));
  t.Train(s, "integral_gain_per_m", "per m", "per m", kOne, Closed(0, 10), 0.01, "handle fraction per (m/s) s of error",
          HS_TRAIN(driving.driver.integral_gain_per_m));
  t.Train(s, "handle_rate_per_s", "1/s", "1/s", kOne, OpenLo(0, 10), 0.05, "fastest handle movement",
          HS_TRAIN(driving.driver.handle_rate_per_s));
  t.Train(s, "coast_time_s", "s", "s", kOne, Closed(0, 600), 5.0, "dwell at idle between power and brake",
          HS_TRAIN(driving.driver.coast_time_s));
  t.Train(s, "control_interval_s", "s", "s", kOne, OpenLo(0, 60), 0.5, "how often the driver acts",
          HS_TRAIN(driving.driver.control_interval_s), ">= solver.step_s");
  t.Train(s, "stop_margin_m", "m", "m", kOne, Closed(0, 1e5), 50.0, "stop this far before the route end",
          HS_TRAIN(driving.driver.stop_margin_m));
  t.Train(s, "apply_overspeed_kmh", "km/h", "m/s", kKmh, Closed(0, 50), 2.0,
          "apply the air brake when this far above the target with the dynamic brake at full",
          HS_TRAIN(driving.driver.apply_overspeed_mps));
  t.Train(s, "release_underspeed_kmh", "km/h", "m/s", kKmh, Closed(0, 100), 6.0, "release when this far below the target",
          HS_TRAIN(driving.driver.release_underspeed_mps));
  t.Train(s, "min_hold_s", "s", "s", kOne, Closed(0, 3600), 40.0, "shortest air-brake application",
          HS_TRAIN(driving.driver.min_hold_s));
  t.Train(s, "recharge_time_s", "s", "s", kOne, Closed(0, 3600), 60.0, "after a release, no new application for this long",
          HS_TRAIN(driving.driver.recharge_time_s));
  t.Train(s, "release_traction_delay_s", "s", "s", kOne, Closed(0, 3600), 30.0,
          "after a release, no traction while the cylinders vent", HS_TRAIN(driving.driver.release_traction_delay_s));
  t.Train(s, "graduate_interval_s", "s", "s", kOne, OpenLo(0, 3600), 20.0, "a further reduction after this long if still too fast",
          HS_TRAIN(driving.driver.graduate_interval_s));
  t.Train(s, "graduate_step_kPa", "kPa", "Pa", kKilo, OpenLo(0, 600), 20.0, "size of a further reduction",
          HS_TRAIN(driving.driver.graduate_step_Pa));
  t.Train(s, "stop_deceleration_mps2", "m/s^2", "m/s^2", kOne, OpenLo(0, 2), 0.12, "planned deceleration of the final stop",
          HS_TRAIN(driving.driver.stop_deceleration_mps2));
}

void AddSolverBindings(TableBuilder& t) {
  const std::string s = "solver";
  t.Train(s, "step_s", "s", "s", kOne, OpenLo(0, 0.1), 0.005, "the step (fixed schemes); adaptive: the first step tried",
          HS_TRAIN(solver.step_s));
  t.Train(s, "max_step_s", "s", "s", kOne, OpenLo(0, 10), 0.5, "adaptive: the largest step", HS_TRAIN(solver.max_step_s));
  t.Train(s, "tolerance_mps", "m/s", "m/s", kOne, OpenLo(0, 1), 1e-4, "adaptive: absolute local error of every velocity",
          HS_TRAIN(solver.tolerance_mps));
  t.Train(s, "relative_tolerance", "", "1", kOne, Closed(0, 1), 1e-4, "adaptive: relative local error of every velocity",
          HS_TRAIN(solver.relative_tolerance));
  t.Train(s, "force_tolerance_kN", "kN", "N", kKilo, OpenLo(0, 1000), 1.0,
          "adaptive: local error of every connection force in one step", HS_TRAIN(solver.force_tolerance_N));
  t.Train(s, "rest_speed_mps", "m/s", "m/s", kOne, Closed(0, 0.1), 1e-3,
          "stick/slip: a vehicle slower than this, with its net force within its hold, is brought to rest",
          HS_TRAIN(solver.rest_speed_mps));
  t.Train(s, "min_step_s", "s", "s", kOne, OpenLo(0, 0.1), 1e-6, "adaptive: smallest step", HS_TRAIN(solver.min_step_s),
          "<= step_s");
  t.Train(s, "output_interval_s", "s", "s", kOne, OpenLo(0, 3600), 1.0, "history sampling interval",
          HS_TRAIN(solver.output_interval_s), ">= step_s");
  t.Train(s, "max_time_s", "s", "s", kOne, OpenLo(0, 30 * 86400.0), 4 * 3600.0, "hard stop of the trip",
          HS_TRAIN(solver.max_time_s));
  t.Train(s, "max_abs_force_kN", "kN", "N", kKilo, OpenLo(0, 1e7), 50000.0, "divergence guard: largest coupler force",
          HS_TRAIN(solver.max_abs_force_N));
  t.Train(s, "max_abs_acceleration_mps2", "m/s^2", "m/s^2", kOne, OpenLo(0, 1e6), 1000.0,
          "divergence guard: largest acceleration", HS_TRAIN(solver.max_abs_acceleration_mps2));
}

#undef HS_TRAIN
#undef HS_VEH

std::vector<Binding> BuildTable() {
  TableBuilder t;
  AddVehicleBindings(t);
  AddGearBindings(t);
  AddAirBrakeBindings(t);
  AddInitialBindings(t);
  AddDriverBindings(t);
  AddSolverBindings(t);
  return std::move(t.out);
}

std::vector<std::string> Split(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t a = 0;
  for (;;) {
    const std::size_t b = path.find('.', a);
    parts.push_back(path.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return parts;
}

std::string ShowValue(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

[[noreturn]] void RangeError(const ParameterRef& p, double v, const std::string& where) {
  throw InputError(p.path + " = " + ShowValue(v) + " is not allowed" + where + ": must be in " +
                   p.binding->RangeText());
}

}  // namespace

std::string Binding::Pattern() const {
  if (section == "vehicle_types") return section + ".<type>." + key;
  if (section == "draft_gears") return section + ".<gear>." + key;
  return section + "." + key;
}

std::string Binding::RangeText() const {
  auto end = [](double v) { return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : Num(v); };
  return std::string(lo_open ? "(" : "[") + end(lo) + ", " + end(hi) + (hi_open ? ")" : "]") +
         (unit.empty() ? "" : " " + unit) + (integer ? ", whole numbers" : "");
}

bool Binding::InRange(double v) const {
  if (!std::isfinite(v)) return false;
  if (integer && v != std::floor(v)) return false;
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Binding::ScopesText() const {
  std::string s;
  auto add = [&](unsigned f, const char* n) {
    if (scopes & f) s += (s.empty() ? "" : ", ") + std::string(n);
  };
  add(kScopeTrain, "train");
  add(kScopeType, owner == Owner::kVehicle ? "type" : "gear");
  add(kScopeConnection, "connection");
  add(kScopeVehicle, "vehicle");
  return s;
}

std::string Binding::DefaultText() const {
  if (!default_text.empty()) return default_text;
  if (!default_value) return "required";
  std::string s = Num(*default_value);
  if (default_locomotive) s += " (locomotives " + Num(*default_locomotive) + ")";
  return s;
}

const std::vector<Binding>& ParameterTable() {
  static const std::vector<Binding> kTable = BuildTable();
  return kTable;
}

std::vector<const Binding*> BindingsAt(const std::string& section, const std::string& prefix) {
  std::vector<const Binding*> out;
  for (const Binding& b : ParameterTable()) {
    if (b.section != section || b.key.compare(0, prefix.size(), prefix) != 0) continue;
    if (b.key.find('.', prefix.size()) != std::string::npos) continue;
    out.push_back(&b);
  }
  return out;
}

ParameterRef ResolveParameter(const TrainModel& m, const std::string& path) {
  ParameterRef ref;
  ref.path = path;
  const std::vector<std::string> parts = Split(path);
  auto known_keys = [&](const std::string& section) {
    std::string list;
    for (const Binding& b : ParameterTable())
      if (b.section == section) list += (list.empty() ? "" : ", ") + b.key;
    return list;
  };
  std::string section, key;
  if (parts.size() >= 3 && (parts[0] == "vehicle_types" || parts[0] == "draft_gears")) {
    section = parts[0];
    ref.element = parts[1];
    for (std::size_t i = 2; i < parts.size(); ++i) key += (i > 2 ? "." : "") + parts[i];
    std::string names;
    if (section == "vehicle_types") {
      for (std::size_t i = 0; i < m.types.size(); ++i) {
        if (m.types[i].name == ref.element) ref.index = static_cast<int>(i);
        names += (names.empty() ? "" : ", ") + m.types[i].name;
      }
    } else {
      for (std::size_t i = 0; i < m.gear_names.size(); ++i) {
        if (m.gear_names[i] == ref.element) ref.index = static_cast<int>(i);
        names += (names.empty() ? "" : ", ") + m.gear_names[i];
      }
    }
    if (ref.index < 0)
      throw InputError(path + ": the scenario has no " + (section == "vehicle_types" ? "vehicle type" : "draft gear") +
                       " '" + ref.element + "' (it has: " + (names.empty() ? "none" : names) + ")");
  } else if (parts.size() >= 3 && parts[0] == "driving" && parts[1] == "auto") {
    section = "driving.auto";
    for (std::size_t i = 2; i < parts.size(); ++i) key += (i > 2 ? "." : "") + parts[i];
  } else if (parts.size() >= 2) {
    section = parts[0];
    for (std::size_t i = 1; i < parts.size(); ++i) key += (i > 1 ? "." : "") + parts[i];
  }
  for (const Binding& b : ParameterTable()) {
    if (b.section == section && b.key == key) {
      ref.binding = &b;
      break;
    }
  }
  if (!ref.binding) {
    const std::string keys = known_keys(section);
    if (keys.empty())
      throw InputError(path + " is not a parameter: the sections with parameters are vehicle_types.<type>, "
                       "draft_gears.<gear>, air_brake, initial, driving.auto and solver (haulsim params lists them)");
    throw InputError(path + " is not a parameter: " + (ref.element.empty() ? section : section + "." + ref.element) +
                     " has: " + keys + " (haulsim params " + section + " lists them)");
  }
  const Binding& b = *ref.binding;
  if (b.locomotive_only && m.types[static_cast<std::size_t>(ref.index)].kind != VehicleKind::kLocomotive)
    throw InputError(path + ": " + b.key + " applies to locomotive types only, and '" + ref.element + "' is a wagon");
  if (b.wedge_spring_only && m.gears[static_cast<std::size_t>(ref.index)].model != DraftGearModel::kWedgeSpring)
    throw InputError(path + ": " + b.key + " applies to wedge-spring gears only, and '" + ref.element +
                     "' is a look-up-table gear (model = \"lookup_table\")");
  return ref;
}

std::vector<std::size_t> ParameterElements(const TrainModel& m, const ParameterRef& p) {
  std::vector<std::size_t> out;
  if (p.binding->owner == Owner::kVehicle) {
    for (std::size_t i = 0; i < m.type_index.size(); ++i)
      if (static_cast<int>(m.type_index[i]) == p.index) out.push_back(i);
  } else if (p.binding->owner == Owner::kConnection) {
    for (std::size_t i = 0; i < m.gear_index.size(); ++i)
      if (static_cast<int>(m.gear_index[i]) == p.index) out.push_back(i);
  }
  return out;
}

void SetParameter(TrainModel& m, const ParameterRef& p, double v) {
  const Binding& b = *p.binding;
  if (!b.InRange(v)) RangeError(p, v, "");
  const double si = b.conversion.ToSi(v);
  switch (b.owner) {
    case Owner::kTrain: b.set_train(m, si); break;
    case Owner::kVehicle:
      b.set_vehicle(m.types[static_cast<std::size_t>(p.index)], si);
      for (std::size_t i = 0; i < m.type_index.size(); ++i)
        if (static_cast<int>(m.type_index[i]) == p.index) b.set_vehicle(m.vehicles[i], si);
      break;
    case Owner::kConnection:
      b.set_gear(m.gears[static_cast<std::size_t>(p.index)], si);
      for (std::size_t i = 0; i < m.gear_index.size(); ++i)
        if (static_cast<int>(m.gear_index[i]) == p.index) b.set_gear(m.connections[i], si);
      break;
  }
}

void SetElementParameter(TrainModel& m, const ParameterRef& p, std::size_t e, double v) {
  const Binding& b = *p.binding;
  const char* what = b.owner == Owner::kVehicle ? "vehicle " : "connection ";
  if (!b.InRange(v)) RangeError(p, v, std::string(" (") + what + std::to_string(e) + ")");
  const double si = b.conversion.ToSi(v);
  if (b.owner == Owner::kVehicle) {
    b.set_vehicle(m.vehicles.at(e), si);
  } else if (b.owner == Owner::kConnection) {
    b.set_gear(m.connections.at(e), si);
  } else {
    throw InputError(p.path + " is a whole-train value: it has no per-element values");
  }
}

double GetParameter(const TrainModel& m, const ParameterRef& p) {
  const Binding& b = *p.binding;
  double si = 0.0;
  switch (b.owner) {
    case Owner::kTrain: si = b.get_train(m); break;
    case Owner::kVehicle: si = b.get_vehicle(m.types[static_cast<std::size_t>(p.index)]); break;
    case Owner::kConnection: si = b.get_gear(m.gears[static_cast<std::size_t>(p.index)]); break;
  }
  return b.conversion.FromSi(si);
}

double GetElementParameter(const TrainModel& m, const ParameterRef& p, std::size_t e) {
  const Binding& b = *p.binding;
  if (b.owner == Owner::kVehicle) return b.conversion.FromSi(b.get_vehicle(m.vehicles.at(e)));
  if (b.owner == Owner::kConnection) return b.conversion.FromSi(b.get_gear(m.connections.at(e)));
  return GetParameter(m, p);
}

void FinishParameters(TrainModel& m) { DeriveArrays(m); }

std::vector<RuleViolation> CheckRules(const TrainModel& m, bool elements) {
  std::vector<RuleViolation> out;
  auto fail = [&](std::string path, std::string element, std::string msg) {
    out.push_back(RuleViolation{std::move(path), std::move(element), std::move(msg)});
  };
  // draft gears: Eq. (1) needs tan(theta) > mu on each side, else the loading force is unbounded
  auto gear = [&](const DraftGearParams& g, const std::string& name, const std::string& element) {
    if (g.model != DraftGearModel::kWedgeSpring) return;
    for (int k = 0; k < 2; ++k) {
      const GearSide& s = k == 0 ? g.draft : g.buff;
      const char* side = k == 0 ? "draft" : "buff";
      const bool st = s.mu_static >= s.mu_kinetic;
      const double mu = st ? s.mu_static : s.mu_kinetic;
      if (!(s.tan_wedge_angle > mu)) {
        std::ostringstream os;
        os << "= " << mu << " is not allowed: Eq. (1) of [Wu2014] needs mu < tan(wedge_angle_deg), and tan("
           << std::atan(s.tan_wedge_angle) * 180.0 / kPi << " deg) = " << s.tan_wedge_angle << "; lower "
           << (st ? "mu_static" : "mu_kinetic") << " or raise wedge_angle_deg";
        fail("draft_gears." + name + "." + side + "." + (st ? "mu_static" : "mu_kinetic"), element, os.str());
      }
    }
  };
  for (std::size_t g = 0; g < m.gears.size(); ++g) gear(m.gears[g], m.gear_names[g], "");
  if (elements)
    for (std::size_t i = 0; i < m.connections.size(); ++i)
      gear(m.connections[i], m.gear_names.at(m.gear_index.at(i)), "connection " + std::to_string(i));
  // air brake pressures
  const AirBrakeCurves& c = m.air_brake.curves;
  auto kpa = [](double pa) { return Num(pa / 1000.0); };
  auto le = [&](double a, double b, const char* key, const std::string& what, double bound) {
    if (!(a <= b)) fail(std::string("air_brake.") + key, "", "= " + kpa(a) + " is not allowed: must be <= " + what + " = " + kpa(bound) + " kPa");
  };
  le(c.min_service_reduction_Pa, c.full_service_reduction_Pa, "min_service_reduction_kPa", "full_service_reduction_kPa",
     c.full_service_reduction_Pa);
  le(c.full_service_reduction_Pa, c.brake_pipe_pressure_Pa, "full_service_reduction_kPa", "brake_pipe_pressure_kPa",
     c.brake_pipe_pressure_Pa);
  le(c.emergency_max_pressure_Pa, c.brake_pipe_pressure_Pa, "emergency_max_pressure_kPa", "brake_pipe_pressure_kPa",
     c.brake_pipe_pressure_Pa);
  le(c.emergency_first_stage_Pa, c.emergency_max_pressure_Pa, "emergency_first_stage_kPa", "emergency_max_pressure_kPa",
     c.emergency_max_pressure_Pa);
  le(c.independent_max_pressure_Pa, c.brake_pipe_pressure_Pa, "independent_max_pressure_kPa", "brake_pipe_pressure_kPa",
     c.brake_pipe_pressure_Pa);
  // solver and driver steps
  const SolverOptions& s = m.solver;
  if (!(s.min_step_s <= s.step_s))
    fail("solver.min_step_s", "", "= " + Num(s.min_step_s) + " is not allowed: must be <= solver.step_s = " + Num(s.step_s) + " s");
  if (!(s.output_interval_s >= s.step_s))
    fail("solver.output_interval_s", "",
         "= " + Num(s.output_interval_s) + " is not allowed: must be >= solver.step_s = " + Num(s.step_s) + " s");
  if (!(m.driving.driver.control_interval_s >= s.step_s))
    fail("driving.auto.control_interval_s", "",
         "= " + Num(m.driving.driver.control_interval_s) + " is not allowed: must be >= solver.step_s = " + Num(s.step_s) + " s");
  // the train starts on the route
  if (!m.route.points().empty()) {
    const double f = m.initial.front_position_m;
    if (!(f >= m.route.start_m() && f <= m.route.end_m()))
      fail("initial.front_position_m", "",
           "= " + Num(f) + " is not allowed: must be within the route, [" + Num(m.route.start_m()) + ", " +
               Num(m.route.end_m()) + "] m");
  }
  return out;
}

std::string FormatParameterTable(const std::string& prefix) {
  std::ostringstream os;
  std::size_t w = 0;
  std::vector<const Binding*> rows;
  for (const Binding& b : ParameterTable()) {
    if (b.Pattern().compare(0, prefix.size(), prefix) != 0) continue;
    rows.push_back(&b);
    w = std::max(w, b.Pattern().size());
  }
  for (const Binding* b : rows) {
    os << b->Pattern() << std::string(w + 2 - b->Pattern().size(), ' ') << "[" << (b->unit.empty() ? "1" : b->unit)
       << "]  default " << b->DefaultText() << "  range " << b->RangeText() << "  scopes " << b->ScopesText() << "\n"
       << std::string(w + 2, ' ') << b->description;
    if (b->locomotive_only) os << "; locomotives only";
    if (b->wedge_spring_only) os << "; wedge-spring gears only";
    if (!b->rule.empty()) os << "; rule: " << b->rule;
    os << "\n";
  }
  return os.str();
}

std::string ParameterTableMarkdown() {
  std::ostringstream os;
  os << "# Parameters\n\n"
     << "<!-- Generated by `haulsim params --markdown` from the parameter table (src/io/parameters.cc).\n"
     << "     Do not edit by hand: tests/cli/params_test.sh fails when this file and the table differ. -->\n\n"
     << "Every number a scenario can set, with its unit in the file, its default, its allowed\n"
     << "range and the scopes it can be set at. The scenario reader, `--set`, sweep\n"
     << "parameters (`[[parameter]]`, whole train or `per = \"connection\"` / `per = \"vehicle\"`)\n"
     << "and calibration parameter blocks all read this one table, so a value that is\n"
     << "refused in one is refused in all, with the same message.\n\n"
     << "Scopes: *train*, one value for the whole train; *type* / *gear*, one value per\n"
     << "vehicle type or draft gear of the library (a path such as\n"
     << "`vehicle_types.C80.mass_t` sets every vehicle of the type); *vehicle* and\n"
     << "*connection*, a value drawn for each vehicle of the type or each connection with\n"
     << "the gear (sweeps with `per`). A *rule* ties a value to others; it is checked after\n"
     << "all values are set. `[a, b]` includes its ends, `(a, b)` excludes them.\n\n"
     << "`haulsim params [PREFIX]` prints the same table in the terminal.\n";
  std::string section;
  for (const Binding& b : ParameterTable()) {
    if (b.section != section) {
      section = b.section;
      os << "\n## `" << (section == "vehicle_types" ? "vehicle_types.<type>" : section == "draft_gears" ? "draft_gears.<gear>" : section)
         << "`\n\n"
         << "| key | unit | SI | default | range | scopes | description |\n"
         << "|---|---|---|---|---|---|---|\n";
    }
    std::string desc = b.description;
    if (b.locomotive_only) desc += "; locomotives only";
    if (b.wedge_spring_only) desc += "; wedge-spring gears only";
    if (!b.rule.empty()) desc += "; rule: " + b.rule;
    for (std::size_t i = 0; (i = desc.find('|', i)) != std::string::npos; i += 2) desc.replace(i, 1, "\\|");
    os << "| `" << b.key << "` | " << (b.unit.empty() ? "1" : b.unit) << " | " << b.si_unit << " | " << b.DefaultText()
       << " | " << b.RangeText() << " | " << b.ScopesText() << " | " << desc << " |\n";
  }
  return os.str();
}

}  // namespace haulsim::io
