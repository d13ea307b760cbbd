#include "io/scenario.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "io/toml_reader.h"

#include "engine/units.h"
#include "io/csv.h"
#include "io/layout.h"
#include "io/parameters.h"

namespace haulsim::io {
namespace fs = std::filesystem;
namespace {

// Reads every binding of the parameter table at one level of a table (its section
// and key prefix), with the table's unit, default and range, and hands each value in
// SI to `apply`. Locomotive-only and wedge-spring-only bindings are read only where
// they apply.
template <typename Apply>
void ReadBound(Reader& r, const std::string& section, const std::string& prefix, Apply apply, bool locomotive = false,
               bool wedge_spring = true) {
  for (const Binding* b : BindingsAt(section, prefix)) {
    if (b->locomotive_only && !locomotive) continue;
    if (b->wedge_spring_only && !wedge_spring) continue;
    const std::string key = b->key.substr(prefix.size());
    std::optional<double> def = locomotive && b->default_locomotive ? b->default_locomotive : b->default_value;
    double v;
    if (b->integer) {
      v = r.Int(key, static_cast<int>(def.value_or(0.0)), static_cast<int>(b->lo), static_cast<int>(b->hi));
    } else {
      v = r.Num(key, def, b->lo, b->hi, b->unit.c_str(), b->lo_open, b->hi_open);
    }
    apply(*b, b->conversion.ToSi(v));
  }
}

// The table of a traction or dynamic-brake envelope (its numbers are bindings).
void ReadEnvelopeTable(Reader& r, ForceEnvelope& e) {
  const auto tab = r.Pairs("table_kmh_kN", "speed km/h, force kN");
  if (!tab.empty()) {
    std::vector<double> x, y;
    for (auto [v, f] : tab) {
      x.push_back(units::KmhToMps(v));
      y.push_back(units::KnToN(f));
    }
    e.table = PiecewiseLinear(std::move(x), std::move(y));
    if (const std::string err = ValidateEnvelope(e); !err.empty())
      r.Fail(r.Node("table_kmh_kN"), "table_kmh_kN", err);
  }
}

VehicleType ReadVehicleType(Reader r, const std::string& name) {
  VehicleType t;
  t.name = name;
  const std::string kind = r.Str("kind", "wagon", {"wagon", "locomotive"});
  t.kind = kind == "locomotive" ? VehicleKind::kLocomotive : VehicleKind::kWagon;
  const bool loco = t.kind == VehicleKind::kLocomotive;
  auto set = [&t](const Binding& b, double si) { b.set_vehicle(t, si); };
  ReadBound(r, "vehicle_types", "", set, loco);
  {
    // air brake rigging and shoes
    Reader b = r.Sub("brake");
    ReadBound(b, "vehicle_types", "brake.", set, loco);
    const std::string shoe = b.Str("shoe", "composite", {"composite", "cast_iron"});
    t.brake.friction = shoe == "cast_iron" ? ShoeFriction::CastIron() : ShoeFriction::Composite();
    b.Done();
  }
  if (loco) {
    for (const char* env : {"traction", "dynamic_brake"}) {
      Reader e = r.Sub(env);
      ReadBound(e, "vehicle_types", std::string(env) + ".", set, loco);
      ReadEnvelopeTable(e, std::string(env) == "traction" ? t.loco.traction : t.loco.dynamic_brake);
      e.Done();
    }
  }
  r.Done();
  return t;
}

void ReadGearSide(Reader r, DraftGearParams& g, const std::string& side) {
  GearSide& s = side == "draft" ? g.draft : g.buff;
  const DraftGearModel model = g.model;
  ReadBound(r, "draft_gears", side + ".", [&g](const Binding& b, double si) { b.set_gear(g, si); }, false,
            model == DraftGearModel::kWedgeSpring);
  if (model == DraftGearModel::kLookupTable) {
    auto table = [&](const char* key) {
      const auto p = r.Pairs(key, "deflection mm beyond the slack, force kN");
      if (p.size() < 2) r.Fail(r.Node(key), key, "needs at least 2 [deflection_mm, force_kN] points");
      std::vector<double> x, y;
      for (auto [d, f] : p) {
        x.push_back(units::MmToM(d));
        y.push_back(units::KnToN(f));
      }
      return PiecewiseLinear(std::move(x), std::move(y));
    };
    s.loading_table = table("loading_mm_kN");
    s.unloading_table = table("unloading_mm_kN");
    // tables start at the end of the slack, carry no negative force, and unloading lies
    // at or below loading everywhere (both piecewise linear: the breakpoints suffice)
    for (const char* key : {"loading_mm_kN", "unloading_mm_kN"}) {
      const PiecewiseLinear& t = std::string(key) == "loading_mm_kN" ? s.loading_table : s.unloading_table;
      if (t.x().front() != 0.0)
        r.Fail(r.Node(key), key, "starts at " + std::to_string(units::MToMm(t.x().front())) +
                                     " mm: must start at 0 mm (the end of the slack)");
      for (double y : t.y())
        if (y < 0.0) r.Fail(r.Node(key), key, "has a negative force " + std::to_string(units::NToKn(y)) + " kN");
    }
    std::vector<double> xs = s.loading_table.x();
    xs.insert(xs.end(), s.unloading_table.x().begin(), s.unloading_table.x().end());
    for (double x : xs) {
      if (s.unloading_table(x) > s.loading_table(x) + 1e-6) {
        std::ostringstream os;
        os << "at " << units::MToMm(x) << " mm gives " << units::NToKn(s.unloading_table(x))
           << " kN, above the loading table's " << units::NToKn(s.loading_table(x))
           << " kN: unloading must lie at or below loading";
        r.Fail(r.Node("unloading_mm_kN"), "unloading_mm_kN", os.str());
      }
    }
  }
  r.Done();
}

DraftGearParams ReadDraftGear(Reader r) {
  DraftGearParams g;
  const std::string model = r.Str("model", "wedge_spring", {"wedge_spring", "lookup_table"});
  g.model = model == "lookup_table" ? DraftGearModel::kLookupTable : DraftGearModel::kWedgeSpring;
  g.smoothing = r.Str("smoothing", "improved", {"improved", "traditional"}) == "traditional"
                    ? Smoothing::kTraditional
                    : Smoothing::kImproved;
  g.smoothing_shape = r.Str("smoothing_shape", "linear", {"linear", "cubic"}) == "cubic" ? SmoothingShape::kCubic
                                                                                        : SmoothingShape::kLinear;
  ReadBound(r, "draft_gears", "", [&g](const Binding& b, double si) { b.set_gear(g, si); });
  ReadGearSide(r.Sub("draft"), g, "draft");
  ReadGearSide(r.Sub("buff"), g, "buff");
  r.Done();
  return g;
}


// [air_brake]: the fitted model's curves (tables in kPa) and the signal sources.
AirBrakeParams ReadAirBrake(Reader r, std::size_t n_vehicles, const std::vector<int>& loco_vehicles) {
  AirBrakeParams p;
  AirBrakeCurves& c = p.curves;
  p.enabled = r.Bool("enabled", true);
  // every number of the section through the parameter table (rules tying them are
  // checked once the scenario is read)
  TrainModel holder;
  ReadBound(r, "air_brake", "", [&holder](const Binding& b, double si) { b.set_train(holder, si); });
  const AirBrakeCurves read = holder.air_brake.curves;
  const double pipe_kPa = units::NToKn(read.brake_pipe_pressure_Pa);
  // f1, f2, f3 tables against the reduction in kPa
  auto curve = [&](const char* key, const PiecewiseLinear& def, double y_scale, const char* units_text,
                   const char* what) {
    std::vector<std::pair<double, double>> pts;
    if (r.Has(key)) {
      pts = r.Pairs(key, units_text);
    } else {
      for (std::size_t i = 0; i < def.size(); ++i) pts.emplace_back(units::NToKn(def.x()[i]), def.y()[i] / y_scale);
      toml::array arr;
      for (auto [x, y] : pts) arr.push_back(toml::array{x, y});
      r.Ignore(key);
      r.Put(key, std::move(arr));
    }
    if (pts.size() < 2) r.Fail(r.Node(key), key, "needs at least 2 [reduction_kPa, value] points");
    std::vector<double> x, y;
    for (auto [a, b] : pts) {
      if (!(b > 0.0)) {
        std::ostringstream os;
        os << "has " << what << " " << b << " at " << a << " kPa: must be > 0";
        r.Fail(r.Node(key), key, os.str());
      }
      if (a < 0.0 || a > pipe_kPa) {
        std::ostringstream os;
        os << "has a reduction of " << a << " kPa: must be in [0, " << pipe_kPa
           << "] kPa (it cannot exceed brake_pipe_pressure_kPa)";
        r.Fail(r.Node(key), key, os.str());
      }
      if (!y.empty() && b * y_scale < y.back()) {
        std::ostringstream os;
        os << "is not monotone: " << what << " falls from " << y.back() / y_scale << " to " << b << " at " << a
           << " kPa (it must not decrease as the reduction grows)";
        r.Fail(r.Node(key), key, os.str());
      }
      x.push_back(units::KnToN(a));
      y.push_back(b * y_scale);
    }
    return PiecewiseLinear(std::move(x), std::move(y));
  };
  c.propagation_speed = curve("f1_propagation_speed_kPa_mps", c.propagation_speed, 1.0,
                              "reduction kPa, propagation speed m/s", "a propagation speed");
  c.max_pressure = curve("f2_max_pressure_kPa_kPa", c.max_pressure, 1000.0, "reduction kPa, cylinder pressure kPa",
                         "a maximum cylinder pressure");
  c.charging_rate = curve("f3_charging_rate_kPa_per_s", c.charging_rate, 1.0, "reduction kPa, beta0 1/s",
                          "a charging rate");
  // the curves as read, with the table's numbers
  {
    AirBrakeCurves merged = read;
    merged.propagation_speed = c.propagation_speed;
    merged.max_pressure = c.max_pressure;
    merged.charging_rate = c.charging_rate;
    c = merged;
  }
  p.dp_delay_s = holder.air_brake.dp_delay_s;
  p.eot_delay_s = holder.air_brake.eot_delay_s;
  // signal sources: by default the lead; "dp" adds every remote locomotive
  const int nmax = static_cast<int>(n_vehicles) - 1;
  const std::string mode = r.Str("sources", "lead", {"lead", "dp", "list"});
  p.sources.clear();
  if (mode == "list") {
    const std::vector<double> veh = r.Numbers("source_vehicles", "vehicle index from the lead");
    const std::vector<double> del = r.Numbers("source_delays_s", "s");
    if (veh.empty()) r.Fail(r.Node("source_vehicles"), "source_vehicles", "is required when sources = \"list\"");
    if (del.size() != veh.size())
      r.Fail(r.Node("source_delays_s"), "source_delays_s",
             "needs one delay per entry of source_vehicles (" + std::to_string(veh.size()) + ")");
    for (std::size_t j = 0; j < veh.size(); ++j) {
      if (veh[j] != std::floor(veh[j]) || veh[j] < 0 || veh[j] > nmax)
        r.Fail(r.Node("source_vehicles"), "source_vehicles",
               "entry " + std::to_string(j + 1) + " = " + std::to_string(veh[j]) +
                   " is outside the consist (allowed: whole numbers 0 to " + std::to_string(nmax) +
                   ", counted from the lead)");
      if (!(del[j] >= 0.0))
        r.Fail(r.Node("source_delays_s"), "source_delays_s", "entry " + std::to_string(j + 1) + " must be >= 0 s");
      p.sources.push_back(BrakeSource{static_cast<int>(veh[j]), del[j], SourceKind::kListed});
    }
  } else {
    for (const char* k : {"source_vehicles", "source_delays_s"})
      if (r.Has(k)) r.Fail(r.Node(k), k, std::string("is only used with sources = \"list\" (sources = \"") + mode + "\")");
    r.Ignore("source_vehicles");
    r.Ignore("source_delays_s");
    p.sources.push_back(BrakeSource{0, 0.0, SourceKind::kLead});
    if (mode == "dp") {
      // every locomotive not adjacent to a previous source is a remote DP unit
      int last = 0;
      for (int v : loco_vehicles) {
        if (v > last + 1) p.sources.push_back(BrakeSource{v, p.dp_delay_s, SourceKind::kRemote});
        last = v;
      }
    }
  }
  const bool eot = r.Bool("eot", false);
  if (eot) p.sources.push_back(BrakeSource{nmax, p.eot_delay_s, SourceKind::kEndOfTrain});
  r.Done();
  return p;
}

// file:line of the value at a dotted path (an included file's, or --set), else `file`
std::string WhereIs(const toml::table& root, const std::string& dotted, const std::string& file) {
  const toml::node* n = &root;
  std::size_t a = 0;
  while (n && a <= dotted.size()) {
    const std::size_t b = dotted.find('.', a);
    const std::string part = dotted.substr(a, b == std::string::npos ? std::string::npos : b - a);
    n = n->is_table() ? n->as_table()->get(part) : nullptr;
    if (b == std::string::npos) break;
    a = b + 1;
  }
  if (!n) return file;
  if (n->source().path) return *n->source().path + ":" + std::to_string(n->source().begin.line);
  return "--set";
}

std::string Resolve(const fs::path& base, const std::string& f) {
  const fs::path p = fs::path(f).is_absolute() ? fs::path(f) : base / f;
  return p.lexically_normal().string();
}

}  // namespace

Scenario LoadScenario(const std::string& path, const ScenarioOptions& options) {
  return LoadScenarioText(ReadText(path), path, options);
}

Scenario LoadScenarioText(const std::string& text, const std::string& path, const ScenarioOptions& options) {
  Scenario sc;
  sc.path = path;
  sc.text = text;
  toml::table root = ResolveIncludes(ParseTomlText(text, path), path, 0);
  for (const std::string& o : options.overrides) ApplyOverride(root, o);
  const fs::path base = fs::absolute(path).parent_path();

  toml::table out;
  Reader top(&root, &out, "", path);
  top.Str("title", "");
  top.Str("description", "");

  // vehicle types and draft gears: every library entry is read and checked
  std::vector<VehicleType> types;
  {
    Reader vt = top.Sub("vehicle_types");
    for (const std::string& name : vt.Keys()) types.push_back(ReadVehicleType(vt.Sub(name), name));
    vt.Done();
  }
  std::vector<std::pair<std::string, DraftGearParams>> gears;
  {
    Reader dg = top.Sub("draft_gears");
    for (const std::string& name : dg.Keys()) gears.emplace_back(name, ReadDraftGear(dg.Sub(name)));
    dg.Done();
  }

  // consist
  Reader consist = top.Sub("consist");
  const std::string layout = consist.Str("layout", std::nullopt);
  const std::string loco_name = consist.Str("locomotive", "HXD1");
  const std::string wagon_name = consist.Str("wagon", "C80");
  std::vector<LayoutTerm> terms;
  try {
    terms = ParseLayout(layout);
  } catch (const InputError& e) {
    consist.Fail(consist.Node("layout"), "layout", std::string("is not a valid layout: ") + e.what());
  }
  std::vector<std::uint16_t> sequence;
  std::size_t n_total = 0;
  for (LayoutTerm& t : terms) {
    std::string name = t.name == "L" ? loco_name : t.name == "W" ? wagon_name : t.name;
    std::size_t idx = types.size();
    for (std::size_t i = 0; i < types.size(); ++i)
      if (types[i].name == name) idx = i;
    if (idx == types.size()) {
      std::string known;
      for (const VehicleType& v : types) known += (known.empty() ? "" : ", ") + v.name;
      consist.Fail(consist.Node("layout"), "layout",
                   "= \"" + layout + "\": unknown vehicle type '" + name + "'" +
                       (t.name != name ? " (the short form '" + t.name + "' stands for it)" : "") +
                       "; known types: " + (known.empty() ? "none (include a vehicle library)" : known));
    }
    t.name = name;
    n_total += static_cast<std::size_t>(t.count);
    if (n_total > 20000) consist.Fail(consist.Node("layout"), "layout", "has more than 20000 vehicles");
    sequence.insert(sequence.end(), static_cast<std::size_t>(t.count), static_cast<std::uint16_t>(idx));
  }
  sc.layout = FormatLayout(terms);
  consist.Done();

  // connections
  Reader conn = top.Sub("connection");
  std::string gear_default = gears.size() == 1 ? gears[0].first : std::string();
  const std::string gear_name = gear_default.empty() ? conn.Str("draft_gear", std::nullopt)
                                                     : conn.Str("draft_gear", gear_default);
  int gear = -1;
  for (std::size_t i = 0; i < gears.size(); ++i)
    if (gears[i].first == gear_name) gear = static_cast<int>(i);
  if (gear < 0) {
    std::string known;
    for (const auto& [nm, g] : gears) known += (known.empty() ? "" : ", ") + nm;
    conn.Fail(conn.Node("draft_gear"), "draft_gear",
              "= \"" + gear_name + "\" names no [draft_gears] entry; known: " + (known.empty() ? "none" : known));
  }
  conn.Done();

  // route
  Reader route = top.Sub("route");
  const std::string route_given = route.Str("file", std::nullopt);
  const std::string route_file = Resolve(base, route_given);
  if (fs::is_directory(route_file))
    route.Fail(route.Node("file"), "file",
               "= \"" + route_given + "\": " + route_file + " is a directory; route.file must name a route CSV file");
  if (!fs::is_regular_file(route_file))
    route.Fail(route.Node("file"), "file", "= \"" + route_given + "\": route file not found (looked for " + route_file + ")");
  route.Done();
  // one read per file for everyone who shares the cache (a sweep's nominal models)
  Route rt;
  if (options.routes) {
    auto it = options.routes->find(route_file);
    if (it == options.routes->end()) it = options.routes->emplace(route_file, ReadRouteCsv(route_file)).first;
    rt = it->second;
  } else {
    rt = ReadRouteCsv(route_file);
  }
  // the resolved config shows the absolute path, so it runs from anywhere
  out["route"].as_table()->insert_or_assign("file", route_file);

  std::vector<DraftGearParams> library;
  for (const auto& [nm, g] : gears) library.push_back(g);
  const std::vector<std::uint16_t> gear_sequence(sequence.empty() ? 0 : sequence.size() - 1,
                                                 static_cast<std::uint16_t>(gear));
  sc.model = AssembleTrain(types, sequence, library, gear_sequence, std::move(rt));
  sc.model.gear_names.clear();
  for (const auto& [nm, g] : gears) sc.model.gear_names.push_back(nm);
  TrainModel& m = sc.model;

  // air brake
  m.air_brake = ReadAirBrake(top.Sub("air_brake"), m.n_vehicles(), m.loco_vehicle);

  // initial conditions
  Reader init = top.Sub("initial");
  const double start = m.route.start_m() + m.train_length_m();
  for (const Binding* b : BindingsAt("initial", "")) {
    // the front position's default is computed: the train just inside the route start
    const double v = b->key == "front_position_m"
                         ? init.Num(b->key, start, b->lo, b->hi, b->unit.c_str(), b->lo_open, b->hi_open)
                         : init.Num(b->key, b->default_value, b->lo, b->hi, b->unit.c_str(), b->lo_open, b->hi_open);
    b->set_train(m, b->conversion.ToSi(v));
  }
  const std::vector<double> vs = init.Numbers("vehicle_speeds_kmh", "km/h");
  if (!vs.empty() && init.Has("speed_kmh"))
    init.Fail(init.Node("speed_kmh"), "speed_kmh",
              "and vehicle_speeds_kmh are both given: give one speed for the whole train or one per vehicle, not both");
  if (!vs.empty()) init.Unrecord("speed_kmh");  // the resolved scenario reads back
  if (!vs.empty() && vs.size() != m.n_vehicles())
    init.Fail(init.Node("vehicle_speeds_kmh"), "vehicle_speeds_kmh",
              "has " + std::to_string(vs.size()) + " entries but the consist has " +
                  std::to_string(m.n_vehicles()) + " vehicles (give one per vehicle, or none)");
  for (std::size_t i = 0; i < vs.size(); ++i) {
    if (!(std::abs(vs[i]) <= 200.0))
      init.Fail(init.Node("vehicle_speeds_kmh"), "vehicle_speeds_kmh",
                "entry " + std::to_string(i + 1) + " = " + std::to_string(vs[i]) +
                    " is not allowed: must be in [-200, 200] km/h");
    m.initial.speed_mps[i] = units::KmhToMps(vs[i]);
  }
  const std::string cs = init.Str("couplers", "neutral", {"neutral", "stretched", "bunched"});
  m.initial.couplers = cs == "stretched" ? CouplerStart::kStretched
                       : cs == "bunched" ? CouplerStart::kBunched
                                         : CouplerStart::kNeutral;
  init.Done();

  // driving
  Reader drv = top.Sub("driving");
  const std::string mode = drv.Str("mode", "auto", {"auto", "schedule", "none"});
  m.driving.mode = mode == "schedule" ? DrivingMode::kSchedule
                   : mode == "none"   ? DrivingMode::kNone
                                      : DrivingMode::kAuto;
  const std::string sched = drv.Str("schedule_file", "");
  if (m.driving.mode == DrivingMode::kSchedule) {
    if (sched.empty()) drv.Fail(drv.Node("mode"), "schedule_file", "is required when driving.mode = \"schedule\"");
    const std::string f = Resolve(base, sched);
    if (fs::is_directory(f))
      drv.Fail(drv.Node("schedule_file"), "schedule_file",
               "= \"" + sched + "\": " + f + " is a directory; driving.schedule_file must name a schedule CSV file");
    if (!fs::is_regular_file(f))
      drv.Fail(drv.Node("schedule_file"), "schedule_file",
               "= \"" + sched + "\": schedule file not found (looked for " + f + ")");
    std::vector<int> lines;
    m.driving.schedule = ReadScheduleCsv(f, &lines);
    for (std::size_t k = 0; k < lines.size(); ++k)
      if (const std::string e = ValidateBrakeCommand(m.air_brake.curves, m.driving.schedule.values()[k].brake);
          !e.empty())
        throw InputError(f + ":" + std::to_string(lines[k]) + ": " + e);
    out["driving"].as_table()->insert_or_assign("schedule_file", f);
  }
  {
    Reader a = drv.Sub("auto");
    ReadBound(a, "driving.auto", "", [&m](const Binding& b, double si) { b.set_train(m, si); });
    m.driving.driver.stop_at_end = a.Bool("stop_at_end", true);
    m.driving.driver.use_air_brake = a.Bool("use_air_brake", true);
    a.Done();
  }
  drv.Done();

  // solver
  Reader sol = top.Sub("solver");
  const std::string scheme =
      sol.Str("scheme", SchemeName(SolverOptions{}.scheme),  // the engine's default
              {"rosenbrock2", "rosenbrock2_midpoint", "rk4", "symplectic_euler"});
  m.solver.scheme = scheme == "rk4"                    ? IntegrationScheme::kRungeKutta4
                    : scheme == "symplectic_euler"     ? IntegrationScheme::kSymplecticEuler
                    : scheme == "rosenbrock2_midpoint" ? IntegrationScheme::kRosenbrock2Midpoint
                                                       : IntegrationScheme::kRosenbrock2;
  m.solver.error_estimate =
      sol.Str("error_estimate", "plain", {"plain", "filtered"}) == "filtered" ? ErrorEstimate::kFiltered
                                                                               : ErrorEstimate::kPlain;
  ReadBound(sol, "solver", "", [&m](const Binding& b, double si) { b.set_train(m, si); });
  m.solver.adaptive = sol.Bool("adaptive", true);
  sol.Done();

  Reader outp = top.Sub("output");
  sc.write_history = outp.Bool("history", true);
  outp.Done();
  top.Done();

  // rules that tie values together, then what the engine needs of every element
  if (const std::vector<RuleViolation> v = CheckRules(m, false); !v.empty())
    throw InputError(WhereIs(root, v[0].path, path) + ": " + v[0].path + " " + v[0].message);
  try {
    Validate(m);
  } catch (const ModelError& e) {
    throw InputError(path + ": " + e.what());
  }
  std::ostringstream os;
  os << "# resolved scenario: every value in force (haulsim " << HAULSIM_VERSION << ")\n"
     << "# source: " << path << "\n";
  EmitTable(os, out, "");
  sc.resolved_toml = os.str();
  return sc;
}

}  // namespace haulsim::io
