#include "io/measured.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>

#include "io/csv.h"
#include "io/input_error.h"
#include "io/toml_reader.h"

namespace haulsim::io {
namespace {
namespace fs = std::filesystem;

// What the metadata may say about a channel: the quantity names include "time",
// which is not a MeasuredChannel (it becomes MeasuredTest::time_s).
enum class Kind { kTime, kCouplerForce, kDeflection, kSpeed, kPressure };

struct Unit {
  const char* name;    // as written in the metadata
  const char* header;  // as it may end a CSV column name ("force_kN")
  double to_si;
};

struct Sign {
  const char* name;
  double factor;  // +1: already haulsim's convention
};

struct KindInfo {
  Kind kind;
  const char* name;
  std::vector<Unit> units;
  std::vector<Sign> signs;  // empty: no sign key
  bool sign_required;
};

const std::vector<KindInfo>& Kinds() {
  static const std::vector<KindInfo> kinds = {
      {Kind::kTime, "time", {{"s", "s", 1.0}, {"ms", "ms", 1e-3}}, {}, false},
      {Kind::kCouplerForce,
       "coupler_force",
       {{"N", "N", 1.0}, {"kN", "kN", 1e3}, {"MN", "MN", 1e6}},
       {{"tension_positive", 1.0}, {"compression_positive", -1.0}},
       true},
      {Kind::kDeflection,
       "deflection",
       {{"m", "m", 1.0}, {"mm", "mm", 1e-3}},
       {{"draft_positive", 1.0}, {"buff_positive", -1.0}},
       true},
      {Kind::kSpeed,
       "speed",
       {{"m/s", "mps", 1.0}, {"km/h", "kmh", 1.0 / 3.6}},
       {{"forward_positive", 1.0}, {"backward_positive", -1.0}},
       false},
      {Kind::kPressure, "pressure", {{"Pa", "Pa", 1.0}, {"kPa", "kPa", 1e3}, {"bar", "bar", 1e5}}, {}, false},
  };
  return kinds;
}

Quantity ToQuantity(Kind k) {
  switch (k) {
    case Kind::kCouplerForce: return Quantity::kCouplerForce;
    case Kind::kDeflection: return Quantity::kDeflection;
    case Kind::kSpeed: return Quantity::kSpeed;
    case Kind::kPressure: return Quantity::kPressure;
    case Kind::kTime: break;
  }
  return Quantity::kCouplerForce;
}

std::string Quoted(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + ("\"" + x + "\"");
  return s;
}

// The unit a CSV column name carries in its last part ("force_kN" -> "kN"), as a
// metadata unit name; empty if the name does not end in a unit.
std::string HeaderUnit(const std::string& column) {
  auto ends = [&](const std::string& tail) {
    return column.size() > tail.size() && column.compare(column.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (ends("_km_h")) return "km/h";
  if (ends("_m_s")) return "m/s";
  const auto us = column.rfind('_');
  if (us == std::string::npos) return {};
  const std::string tail = column.substr(us + 1);
  for (const KindInfo& k : Kinds())
    for (const Unit& u : k.units)
      if (tail == u.header) return u.name;
  return {};
}

int LineOf(const toml::node* n) { return n ? static_cast<int>(n->source().begin.line) : 0; }

std::string Num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// What the metadata says about one channel, before the CSV is read.
struct ChannelSpec {
  Kind kind = Kind::kTime;
  const Unit* unit = nullptr;
  double sign = 1.0;
  double offset = 0.0;  // in the channel's unit
  int unit_line = 0;
  int column_line = 0;
  MeasuredChannel ch;
};

ChannelSpec ReadChannel(toml::table& tbl, std::size_t index, const std::string& meta, TestType type, int vehicles) {
  ChannelSpec spec;
  spec.ch.meta_line = LineOf(&tbl);
  // the name first, so that every later message names the channel
  const toml::node* name_node = tbl.get("name");
  std::string name;
  if (name_node && name_node->is_string()) name = *name_node->value<std::string>();
  const std::string prefix = name.empty() ? "channel[" + std::to_string(index + 1) + "]" : "channel." + name;
  toml::table out;
  Reader r(&tbl, &out, prefix, meta);
  spec.ch.name = r.Str("name", std::nullopt);
  if (spec.ch.name.empty()) r.Fail(r.Node("name"), "name", "must not be empty");
  for (char c : spec.ch.name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      r.Fail(r.Node("name"), "name", "= \"" + spec.ch.name + "\": use letters, digits, '_' and '-' only");

  const std::string quantity = r.Str("quantity", std::nullopt);
  const KindInfo* info = nullptr;
  std::vector<std::string> names;
  for (const KindInfo& k : Kinds()) {
    names.emplace_back(k.name);
    if (quantity == k.name) info = &k;
  }
  if (!info) r.Fail(r.Node("quantity"), "quantity", "= \"" + quantity + "\" is not allowed: must be one of " + Quoted(names));
  spec.kind = info->kind;
  const bool impact = type == TestType::kImpact;
  const bool fits = spec.kind == Kind::kTime || (impact ? spec.kind != Kind::kPressure : spec.kind == Kind::kPressure);
  if (!fits)
    r.Fail(r.Node("quantity"), "quantity",
           "= \"" + quantity + "\" does not belong in " +
               (impact ? "an impact test (allowed: time, coupler_force, deflection, speed)"
                       : "a brake-rig test (allowed: time, pressure)"));

  spec.ch.column = r.Str("column", std::nullopt);
  spec.column_line = LineOf(r.Node("column"));
  if (spec.ch.column.empty()) r.Fail(r.Node("column"), "column", "must not be empty");

  spec.ch.unit = r.Str("unit", std::nullopt);
  spec.unit_line = LineOf(r.Node("unit"));
  std::vector<std::string> units;
  for (const Unit& u : info->units) {
    units.emplace_back(u.name);
    if (spec.ch.unit == u.name) spec.unit = &u;
  }
  if (!spec.unit)
    r.Fail(r.Node("unit"), "unit",
           "= \"" + spec.ch.unit + "\" is not allowed for quantity " + info->name + ": must be one of " + Quoted(units));

  if (info->signs.empty()) {
    if (r.Has("sign")) r.Fail(r.Node("sign"), "sign", std::string("does not apply to quantity ") + info->name);
  } else {
    std::vector<std::string> signs;
    for (const Sign& s : info->signs) signs.emplace_back(s.name);
    if (info->sign_required && !r.Has("sign"))
      r.Fail(nullptr, "sign", std::string("is required for quantity ") + info->name + " (one of " + Quoted(signs) + ")");
    spec.ch.sign = r.Str("sign", std::string(info->signs.front().name));
    const Sign* sign = nullptr;
    for (const Sign& s : info->signs)
      if (spec.ch.sign == s.name) sign = &s;
    if (!sign)
      r.Fail(r.Node("sign"), "sign",
             "= \"" + spec.ch.sign + "\" is not allowed for quantity " + info->name + ": must be one of " + Quoted(signs));
    spec.sign = sign->factor;
  }

  const bool per_vehicle = spec.kind == Kind::kSpeed || spec.kind == Kind::kPressure;
  if (per_vehicle) {
    if (!r.Has("vehicle"))
      r.Fail(nullptr, "vehicle",
             std::string("is required for quantity ") + info->name + " (the vehicle index from the lead, 0 to " +
                 std::to_string(vehicles - 1) + ")");
    spec.ch.vehicle = r.Int("vehicle", 0, 0, vehicles - 1);
  } else if (r.Has("vehicle")) {
    r.Fail(r.Node("vehicle"), "vehicle",
           std::string("does not apply to quantity ") + info->name +
               (impact ? " (an impact test has one connection, between vehicles 0 and 1)" : ""));
  }

  if (spec.kind == Kind::kTime) {
    for (const char* k : {"offset", "noise"})
      if (r.Has(k)) r.Fail(r.Node(k), k, "does not apply to the time channel");
  } else {
    const double any = std::numeric_limits<double>::infinity();
    spec.offset = r.Num("offset", 0.0, -any, any, spec.unit->name);
    spec.ch.offset = spec.offset * spec.unit->to_si;
    const double noise = r.Num("noise", 0.0, -any, any, spec.unit->name);
    if (noise < 0.0)
      r.Fail(r.Node("noise"), "noise", "= " + Num(noise) + " is not allowed: one standard deviation, >= 0 (0: not known)");
    spec.ch.noise = noise * spec.unit->to_si;
  }
  r.Done();
  if (spec.kind != Kind::kTime) spec.ch.quantity = ToQuantity(spec.kind);
  return spec;
}

fs::path Resolve(const std::string& meta, const std::string& file) {
  const fs::path p(file);
  if (p.is_absolute()) return p.lexically_normal();
  return (fs::path(meta).parent_path() / p).lexically_normal();
}

}  // namespace

const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kCouplerForce: return "coupler_force";
    case Quantity::kDeflection: return "deflection";
    case Quantity::kSpeed: return "speed";
    case Quantity::kPressure: return "pressure";
  }
  return "?";
}

const char* SiUnit(Quantity q) {
  switch (q) {
    case Quantity::kCouplerForce: return "N";
    case Quantity::kDeflection: return "m";
    case Quantity::kSpeed: return "m/s";
    case Quantity::kPressure: return "Pa";
  }
  return "1";
}

const MeasuredChannel* MeasuredTest::Find(Quantity q, int vehicle) const {
  for (const MeasuredChannel& c : channels)
    if (c.quantity == q && (vehicle < 0 || c.vehicle == vehicle)) return &c;
  return nullptr;
}

MeasuredTest ReadMeasuredTest(const std::string& meta_path) {
  toml::table root = ParseToml(meta_path);
  toml::table out;
  Reader top(&root, &out, "", meta_path);
  MeasuredTest t;
  t.meta_path = meta_path;
  t.id = fs::path(meta_path).stem().string();

  const std::string type = top.Str("type", std::nullopt);
  if (type == "impact") {
    t.type = TestType::kImpact;
  } else if (type == "brake_rig") {
    t.type = TestType::kBrakeRig;
  } else {
    top.Fail(top.Node("type"), "type", "= \"" + type + "\" is not allowed: must be one of \"impact\", \"brake_rig\"");
  }
  const bool impact = t.type == TestType::kImpact;

  const std::string data = top.Str("data", std::nullopt);
  if (data.empty()) top.Fail(top.Node("data"), "data", "must name the CSV file");
  const fs::path data_path = Resolve(meta_path, data);
  t.data_path = data_path.string();
  if (!fs::is_regular_file(data_path))
    top.Fail(top.Node("data"), "data", "= \"" + data + "\": file not found (looked for " + t.data_path + ")");

  t.description = top.Str("description", std::nullopt);
  if (t.description.find_first_not_of(" \t\r\n") == std::string::npos)
    top.Fail(top.Node("description"), "description", "must say what the test is (it is empty)");
  t.sample_rate_Hz = top.Num("sample_rate_Hz", std::nullopt, 0.0, 1e7, "Hz", true);
  const int rate_line = LineOf(top.Node("sample_rate_Hz"));

  // the table of the test type; the other one must not be there
  const char* own = impact ? "impact" : "brake_rig";
  const char* other = impact ? "brake_rig" : "impact";
  if (top.Has(other))
    top.Fail(top.Node(other), other, "is given but type = \"" + type + "\" (give [" + own + "] instead)");
  if (!top.Has(own)) top.Fail(nullptr, own, "table is required for type = \"" + type + "\"");
  int vehicles = 2;
  if (impact) {
    Reader im = top.Sub("impact");
    if (!im.Has("masses_t"))
      im.Fail(nullptr, "masses_t", "is required: [front (struck, standing) wagon, rear (running) wagon] in t");
    const std::vector<double> m = im.Numbers("masses_t", "t");
    if (m.size() != 2)
      im.Fail(im.Node("masses_t"), "masses_t",
              "must give exactly 2 masses (front wagon, rear wagon), not " + std::to_string(m.size()));
    for (double mt : m) {
      if (!(mt > 0.0 && mt <= 1000.0))
        im.Fail(im.Node("masses_t"), "masses_t", "= " + Num(mt) + " is not allowed: must be in (0, 1000] t");
      t.masses_kg.push_back(mt * 1000.0);
    }
    t.impact_speed_mps = im.Num("speed_kmh", std::nullopt, 0.0, 50.0, "km/h", true) / 3.6;
    t.time_zero = im.Str("time_zero", std::nullopt);
    if (t.time_zero != "neutral")
      im.Fail(im.Node("time_zero"), "time_zero",
              "= \"" + t.time_zero +
                  "\" is not allowed: must be \"neutral\" (t = 0 when the struck connection is at its neutral "
                  "position, the start of the free slack)");
    im.Done();
  } else {
    Reader rig = top.Sub("brake_rig");
    if (!rig.Has("cars")) rig.Fail(nullptr, "cars", "is required (the number of cars on the rig)");
    t.cars = rig.Int("cars", 1, 1, 10000);
    vehicles = t.cars;
    t.application = rig.Str("application", std::nullopt);
    if (t.application != "full_service" && t.application != "service" && t.application != "emergency")
      rig.Fail(rig.Node("application"), "application",
               "= \"" + t.application + "\" is not allowed: must be one of \"full_service\", \"service\", \"emergency\"");
    if (t.application != "emergency") {
      t.reduction_Pa = rig.Num("reduction_kPa", std::nullopt, 0.0, 1000.0, "kPa", true) * 1e3;
    } else if (rig.Has("reduction_kPa")) {
      rig.Fail(rig.Node("reduction_kPa"), "reduction_kPa",
               "applies to service applications only (an emergency application vents the whole brake pipe)");
    }
    if (rig.Has("car_length_m")) t.car_length_m = rig.Num("car_length_m", std::nullopt, 0.0, 100.0, "m", true);
    t.time_zero = rig.Str("time_zero", std::nullopt);
    if (t.time_zero != "application")
      rig.Fail(rig.Node("time_zero"), "time_zero",
               "= \"" + t.time_zero +
                   "\" is not allowed: must be \"application\" (t = 0 when the brake valve is moved)");
    rig.Done();
  }

  // the channels
  top.Ignore("channel");
  toml::node* chan_node = root.get("channel");
  if (!chan_node) top.Fail(nullptr, "channel", "is missing: give one [[channel]] table per channel");
  toml::array* chans = chan_node->as_array();
  if (!chans) top.Fail(chan_node, "channel", "must be an array of tables ([[channel]])");
  std::vector<ChannelSpec> specs;
  for (std::size_t i = 0; i < chans->size(); ++i) {
    toml::table* tbl = (*chans)[i].as_table();
    if (!tbl) top.Fail(&(*chans)[i], "channel", "must be an array of tables ([[channel]])");
    specs.push_back(ReadChannel(*tbl, i, meta_path, t.type, vehicles));
  }
  top.Done();

  // one time channel; no channel named twice or measuring the same thing twice
  const ChannelSpec* time = nullptr;
  bool has_gear = false, has_pressure = false;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ChannelSpec& s = specs[i];
    const std::string at = meta_path + ":" + std::to_string(s.ch.meta_line) + ": channel." + s.ch.name;
    for (std::size_t j = 0; j < i; ++j) {
      const ChannelSpec& o = specs[j];
      if (o.ch.name == s.ch.name)
        throw InputError(at + ": the name is used twice (first at line " + std::to_string(o.ch.meta_line) + ")");
      if (s.kind != Kind::kTime && o.kind == s.kind && o.ch.vehicle == s.ch.vehicle)
        throw InputError(at + ": measures the same " + QuantityName(s.ch.quantity) +
                         (s.ch.vehicle >= 0 ? " of vehicle " + std::to_string(s.ch.vehicle) : std::string()) +
                         " as channel '" + o.ch.name + "' (line " + std::to_string(o.ch.meta_line) +
                         "); give each once");
    }
    if (s.kind == Kind::kTime) {
      if (time)
        throw InputError(at + ": a second time channel (the first is '" + time->ch.name + "', line " +
                         std::to_string(time->ch.meta_line) + "); a test has exactly one");
      time = &s;
    }
    has_gear = has_gear || s.kind == Kind::kCouplerForce || s.kind == Kind::kDeflection;
    has_pressure = has_pressure || s.kind == Kind::kPressure;
  }
  const std::string meta_at = meta_path + ":" + std::to_string(LineOf(chan_node)) + ": ";
  if (!time) throw InputError(meta_at + "no channel has quantity = \"time\"; a test needs exactly one");
  if (impact && !has_gear)
    throw InputError(meta_at + "an impact test needs a coupler_force or a deflection channel");
  if (!impact && !has_pressure) throw InputError(meta_at + "a brake-rig test needs at least one pressure channel");

  // the CSV
  const CsvTable csv = ReadCsv(t.data_path, true);
  const std::string header_at = t.data_path + ":" + std::to_string(csv.header_line);
  if (csv.rows() < 2)
    throw InputError(header_at + ": has " + std::to_string(csv.rows()) + " data rows; a test needs at least 2");
  std::string columns;
  for (const std::string& n : csv.names) columns += (columns.empty() ? "" : ", ") + n;
  t.csv_line = csv.line;
  for (ChannelSpec& s : specs) {
    const std::string at = meta_path + ":" + std::to_string(s.column_line) + ": channel." + s.ch.name;
    const int c = csv.Column(s.ch.column);
    if (c < 0)
      throw InputError(at + ".column = \"" + s.ch.column + "\": " + t.data_path + " has no such column (" +
                       header_at + " names: " + columns + ")");
    const std::string hu = HeaderUnit(s.ch.column);
    if (!hu.empty() && hu != s.ch.unit)
      throw InputError(meta_path + ":" + std::to_string(s.unit_line) + ": channel." + s.ch.name + ".unit = \"" +
                       s.ch.unit + "\" contradicts the CSV column '" + s.ch.column + "' (" + header_at +
                       "), whose name says " + hu);
    const std::vector<double>& raw = csv.columns[static_cast<std::size_t>(c)];
    std::vector<double> v(raw.size());
    for (std::size_t r = 0; r < raw.size(); ++r) {
      if (std::isnan(raw[r]))
        throw InputError(t.data_path + ":" + std::to_string(csv.line[r]) + ": channel '" + s.ch.name + "' (column '" +
                         s.ch.column + "'): empty or NaN cell; every sample of a channel in use needs a number");
      v[r] = s.sign * (raw[r] - s.offset) * s.unit->to_si;
    }
    if (s.kind == Kind::kTime) {
      t.time_s = std::move(v);
      t.time_channel = s.ch.name;
    } else {
      s.ch.values = std::move(v);
    }
  }

  // time: strictly increasing, at the stated sample rate
  const std::string time_at = "time channel '" + time->ch.name + "' (column '" + time->ch.column + "')";
  const double dt_nominal = 1.0 / t.sample_rate_Hz;
  for (std::size_t r = 1; r < t.time_s.size(); ++r) {
    const double dt = t.time_s[r] - t.time_s[r - 1];
    const std::string row_at = t.data_path + ":" + std::to_string(csv.line[r]) + ": " + time_at + ": ";
    if (!(dt > 0.0))
      throw InputError(row_at + Num(t.time_s[r]) + " s is not after the previous sample's " + Num(t.time_s[r - 1]) +
                       " s (line " + std::to_string(csv.line[r - 1]) + "); time must increase strictly");
    if (dt > 1.5 * dt_nominal || dt < 0.5 * dt_nominal)
      throw InputError(row_at + "step " + Num(dt) + " s from the previous sample (line " +
                       std::to_string(csv.line[r - 1]) + ") is not the sampling interval " + Num(dt_nominal) +
                       " s of sample_rate_Hz = " + Num(t.sample_rate_Hz) + " (" + meta_path + ":" +
                       std::to_string(rate_line) + "): a gap or an irregular sample");
  }
  const double rate = static_cast<double>(t.time_s.size() - 1) / t.duration_s();
  if (std::abs(rate / t.sample_rate_Hz - 1.0) > 0.01)
    throw InputError(meta_path + ":" + std::to_string(rate_line) + ": sample_rate_Hz = " + Num(t.sample_rate_Hz) +
                     " does not match the " + time_at + " of " + t.data_path + ", which gives " + Num(rate) +
                     " Hz over lines " + std::to_string(csv.line.front()) + " to " + std::to_string(csv.line.back()) +
                     " (allowed: within 1 %)");

  for (ChannelSpec& s : specs)
    if (s.kind != Kind::kTime) t.channels.push_back(std::move(s.ch));
  return t;
}

std::vector<MeasuredTest> ReadCampaign(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir + ": campaign folder not found");
  if (!fs::is_regular_file(fs::path(dir) / "README.md"))
    throw InputError(dir + ": a campaign folder needs a README.md saying where its tests come from");
  std::vector<fs::path> metas;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".toml") metas.push_back(e.path());
  if (metas.empty()) throw InputError(dir + ": no test metadata (*.toml) in the campaign folder");
  std::sort(metas.begin(), metas.end(),
            [](const fs::path& a, const fs::path& b) { return a.stem().string() < b.stem().string(); });
  std::vector<MeasuredTest> tests;
  for (const fs::path& p : metas) tests.push_back(ReadMeasuredTest(p.string()));
  return tests;
}

}  // namespace haulsim::io
