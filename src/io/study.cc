#include "io/study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "io/hdf5_file.h"
#include "io/layout.h"
#include "io/outputs.h"
#include "io/scenario.h"
#include "io/toml_reader.h"

namespace haulsim::io {
namespace fs = std::filesystem;

bool LimitUnitFactor(const std::string& unit, double* factor) {
  static const std::map<std::string, double> kUnits = {
      {"", 1.0},   {"N", 1.0},   {"kN", 1e3},   {"MN", 1e6},   {"m/s^2", 1.0}, {"g", 9.80665}, {"m", 1.0},
      {"km", 1e3}, {"s", 1.0},   {"min", 60.0}, {"h", 3600.0}, {"J", 1.0},     {"kJ", 1e3},    {"MJ", 1e6},
      {"kWh", 3.6e6}, {"m/s", 1.0}, {"km/h", 1 / 3.6}, {"Pa", 1.0}, {"kPa", 1e3}};
  const auto it = kUnits.find(unit);
  if (it == kUnits.end()) return false;
  *factor = it->second;
  return true;
}

namespace {

// "max_buff_force <= 2250 kN": output name, bound in SI
LimitSpec ParseLimit(const std::string& text, const std::string& where) {
  std::istringstream is(text);
  std::string name, op, unit;
  double v = 0.0;
  const bool parsed = static_cast<bool>(is >> name >> op >> v);
  is >> unit;
  // the units each output's SI unit may be written in
  static const std::map<std::string, std::vector<std::string>> kCompatible = {
      {"N", {"", "N", "kN", "MN"}}, {"m/s^2", {"", "m/s^2", "g"}}, {"s", {"", "s", "min", "h"}},
      {"m", {"", "m", "km"}},       {"m/s", {"", "m/s", "km/h"}},  {"Pa", {"", "Pa", "kPa"}},
      {"J", {"", "J", "kJ", "MJ", "kWh"}}};
  const OutputSpec* output = FindSweepOutput(name);
  bool fits = false;
  if (output) {
    const auto it = kCompatible.find(output->units);  // a unit not listed: only SI or none
    fits = unit.empty() || unit == output->units;
    if (it != kCompatible.end())
      for (const std::string& u : it->second) fits = fits || u == unit;
  }
  double factor = 1.0;
  if (!parsed || !output || op != "<=" || !std::isfinite(v) || !LimitUnitFactor(unit, &factor) || !fits) {
    throw InputError(where + ": limit \"" + text +
                     "\" is not understood: write \"<output> <= <number> <unit>\", e.g. \"max_buff_force <= 2250 kN\"; "
                     "outputs: " + SweepOutputNames() +
                     "; units: N, kN, MN, m/s^2, g, m, km, s, min, h, J, kJ, MJ, kWh, m/s, km/h, Pa, kPa");
  }
  return LimitSpec{name, v * factor, text};
}

}  // namespace

StudySpec LoadStudy(const std::string& path, const std::vector<std::string>& overrides) {
  return LoadStudyText(ReadText(path), path, overrides);
}

StudySpec LoadStudyText(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  StudySpec st;
  st.path = path;
  st.text = text;
  st.overrides = overrides;
  toml::table root = ParseTomlText(text, path);
  for (const std::string& o : overrides) ApplyOverride(root, o);
  const fs::path base = fs::absolute(path).parent_path();
  toml::table out;
  Reader top(&root, &out, "", path);
  top.Str("title", "");
  top.Str("description", "");
  const std::string scen = top.Str("scenario", std::nullopt);
  st.scenario_path = (fs::path(scen).is_absolute() ? fs::path(scen) : base / scen).lexically_normal().string();
  if (fs::is_directory(st.scenario_path))
    top.Fail(top.Node("scenario"), "scenario",
             "= \"" + scen + "\": " + st.scenario_path + " is a directory; scenario must name the base scenario TOML file");
  if (!fs::is_regular_file(st.scenario_path))
    top.Fail(top.Node("scenario"), "scenario", "= \"" + scen + "\": file not found (looked for " + st.scenario_path + ")");
  out.insert_or_assign("scenario", st.scenario_path);
  {
    toml::array arr;
    if (const toml::node* n = top.Node("set")) {
      if (!n->is_array()) top.Fail(n, "set", "must be an array of \"path=value\" strings");
      for (const auto& e : *n->as_array()) {
        if (!e.is_string()) top.Fail(n, "set", "must be an array of \"path=value\" strings");
        st.scenario_overrides.push_back(*e.value<std::string>());
        arr.push_back(st.scenario_overrides.back());
      }
    }
    top.Ignore("set");
    top.Put("set", std::move(arr));
  }
  st.seed = static_cast<std::uint64_t>(top.Num("seed", 1, 0, 9.0e15, "(an integer)"));
  out.insert_or_assign("seed", static_cast<std::int64_t>(st.seed));
  st.method = top.Str("design", "monte_carlo", {"grid", "monte_carlo", "lhs", "sobol", "saltelli", "morris"});
  st.samples = top.Int("samples", 16, 1, 10000000);
  st.morris_levels = top.Int("morris_levels", 4, 2, 64);
  if (st.morris_levels % 2) top.Fail(top.Node("morris_levels"), "morris_levels", "= " + std::to_string(st.morris_levels) + " must be even");
  st.grid_levels = top.Int("grid_levels", 3, 1, 1000);
  st.on_failure = top.Str("on_failure", "continue", {"continue", "abort"});
  {
    toml::array arr;
    if (const toml::node* n = top.Node("outputs")) {
      if (!n->is_array()) top.Fail(n, "outputs", "must be an array of output names");
      for (const auto& e : *n->as_array()) {
        const std::string name = e.value<std::string>().value_or("");
        if (!FindSweepOutput(name))
          top.Fail(n, "outputs", "has an unknown output \"" + name + "\" (allowed: " + SweepOutputNames() + ")");
        st.outputs.push_back(name);
      }
    } else {
      for (const OutputSpec* o : SweepOutputs()) st.outputs.push_back(o->name);
    }
    for (const std::string& o : st.outputs) arr.push_back(o);
    top.Ignore("outputs");
    top.Put("outputs", std::move(arr));
  }
  {
    toml::array arr;
    if (const toml::node* n = top.Node("limits")) {
      if (!n->is_array()) top.Fail(n, "limits", "must be an array of strings like \"max_buff_force <= 2250 kN\"");
      for (const auto& e : *n->as_array()) {
        st.limits.push_back(ParseLimit(e.value<std::string>().value_or(""), top.Where(n) + ": limits"));
        if (std::find(st.outputs.begin(), st.outputs.end(), st.limits.back().output) == st.outputs.end())
          top.Fail(n, "limits", "names \"" + st.limits.back().output + "\", which is not in outputs");
        arr.push_back(st.limits.back().text);
      }
    }
    top.Ignore("limits");
    top.Put("limits", std::move(arr));
  }
  {
    Reader h = top.Sub("histories");
    st.keep_first = h.Int("first", 0, 0, 100000);
    st.keep_worst = h.Int("worst", 0, 0, 100000);
    st.keep_all = h.Bool("all", false);
    st.worst_by = h.Str("worst_by", "max_buff_force");
    if (!FindSweepOutput(st.worst_by))
      h.Fail(h.Node("worst_by"), "worst_by",
             "= \"" + st.worst_by + "\" is not an output name (allowed: " + SweepOutputNames() + ")");
    if (st.keep_worst > 0 && std::find(st.outputs.begin(), st.outputs.end(), st.worst_by) == st.outputs.end())
      h.Fail(h.Node("worst_by"), "worst_by", "= \"" + st.worst_by + "\" is not in the study's outputs");
    st.history_interval_s = h.Num("interval_s", 1.0, 0, 3600, "s", true);
    h.Done();
  }

  // parameters: an array of tables (none needed when a calibration is drawn from)
  const toml::node* pn = top.Node("parameter");
  top.Ignore("parameter");
  const toml::node* cn = top.Node("calibration");
  top.Ignore("calibration");
  const bool has_cal = cn && cn->is_array_of_tables() && !cn->as_array()->empty();
  if (cn && !has_cal) top.Fail(cn, "calibration", "must be [[calibration]] tables with file = \"FIT.h5\"");
  if (!has_cal && (!pn || !pn->is_array_of_tables() || pn->as_array()->empty()))
    top.Fail(pn, "parameter", "needs at least one [[parameter]] table (path = \"...\" and a distribution)");
  if (pn && !pn->is_array_of_tables())
    top.Fail(pn, "parameter", "must be [[parameter]] tables (path = \"...\" and a distribution)");
  toml::array out_params;
  int idx = 0;
  toml::array empty_params;
  for (auto& e : pn ? *const_cast<toml::node*>(pn)->as_array() : empty_params) {
    ++idx;
    toml::table* t = e.as_table();
    toml::table pout;
    Reader r(t, &pout, "parameter[" + std::to_string(idx) + "]", path);
    // unknown keys and a wrong distribution name first: the keys read next depend on them
    static const std::set<std::string> kParamKeys = {"path", "name", "per", "distribution", "min", "max", "mean",
                                                     "std", "mu", "sigma", "values", "weights", "levels"};
    for (auto&& [key, node] : *t) {
      if (!kParamKeys.count(std::string(key.str())))
        r.Fail(&node, std::string(key.str()),
               "is an unknown key (allowed: path, name, per, distribution, min, max, mean, std, mu, sigma, values, "
               "weights, levels)");
    }
    if (const toml::node* dn = r.Node("distribution")) {
      const std::string d = dn->value<std::string>().value_or("");
      if (d != "uniform" && d != "normal" && d != "truncated_normal" && d != "lognormal" && d != "discrete")
        r.Fail(dn, "distribution",
               "= \"" + d + "\" is not allowed: must be one of \"uniform\", \"normal\", \"truncated_normal\", "
               "\"lognormal\", \"discrete\"");
    }
    ParameterSpec p;
    p.line = static_cast<int>(t->source().begin.line);
    p.path = r.Str("path", std::nullopt);
    p.name = r.Str("name", p.path);
    p.per = r.Str("per", "all", {"all", "connection", "vehicle"});
    p.units = "(in the path's unit, see haulsim params)";  // the plan takes the unit from the parameter table
    if (p.path == "consist.layout") {
      p.units = "1";
      const toml::node* vn = r.Node("values");
      r.Ignore("values");
      if (!vn || !vn->is_array() || vn->as_array()->empty())
        r.Fail(vn ? vn : nullptr, "values", "must list the layouts to choose from, e.g. [\"2L+108W+2L\", \"2L+54W+2L+54W\"]");
      toml::array vals;
      for (const auto& v : *vn->as_array()) {
        const std::string lay = v.value<std::string>().value_or("");
        try {
          ParseLayout(lay);
        } catch (const InputError& err) {
          r.Fail(vn, "values", std::string("has an invalid layout: ") + err.what());
        }
        p.layouts.push_back(lay);
        vals.push_back(lay);
      }
      r.Put("values", std::move(vals));
      p.dist.kind = "discrete";
      for (std::size_t k = 0; k < p.layouts.size(); ++k) p.dist.values.push_back(static_cast<double>(k));
      p.dist.weights = r.Numbers("weights", "(relative)");
      if (p.dist.weights.empty()) p.dist.weights.assign(p.layouts.size(), 1.0);
      if (p.per != "all") r.Fail(r.Node("per"), "per", "must be \"all\" for consist.layout");
    } else {
      DistributionSpec& d = p.dist;
      d.kind = r.Str("distribution", "uniform", {"uniform", "normal", "truncated_normal", "lognormal", "discrete"});
      if (d.kind == "uniform" || d.kind == "truncated_normal") {
        d.min = r.Num("min", std::nullopt, -1e300, 1e300, p.units.c_str());
        d.max = r.Num("max", std::nullopt, -1e300, 1e300, p.units.c_str());
        if (!(d.min < d.max)) {
          std::ostringstream os;
          os << "min = " << d.min << " is not below max = " << d.max << " (a " << d.kind << " distribution needs min < max)";
          r.Fail(r.Node("min"), "", os.str());
        }
      }
      if (d.kind == "normal" || d.kind == "truncated_normal") {
        d.mean = r.Num("mean", std::nullopt, -1e300, 1e300, p.units.c_str());
        d.std = r.Num("std", std::nullopt, 0, 1e300, p.units.c_str(), true);
      }
      if (d.kind == "lognormal") {
        d.mu = r.Num("mu", std::nullopt, -1e300, 1e300, "(mean of ln x)");
        d.sigma = r.Num("sigma", std::nullopt, 0, 1e300, "(std of ln x)", true);
      }
      if (d.kind == "discrete") {
        d.values = r.Numbers("values", p.units.c_str());
        if (d.values.empty()) r.Fail(r.Node("values"), "values", "must list at least one value");
        d.weights = r.Numbers("weights", "(relative)");
        if (d.weights.empty()) d.weights.assign(d.values.size(), 1.0);
      }
      d.levels = r.Int("levels", 0, 0, 1000);
    }
    if (!p.dist.weights.empty()) {
      if (p.dist.weights.size() != p.dist.values.size())
        r.Fail(r.Node("weights"), "weights", "needs one weight per value (" + std::to_string(p.dist.values.size()) + ")");
      double sum = 0.0;
      for (double w : p.dist.weights) {
        if (!(w >= 0.0)) r.Fail(r.Node("weights"), "weights", "must be >= 0");
        sum += w;
      }
      if (!(sum > 0.0)) r.Fail(r.Node("weights"), "weights", "must not all be zero");
      for (double& w : p.dist.weights) w /= sum;
    }
    r.Done();
    st.parameters.push_back(p);
    out_params.push_back(std::move(pout));
  }
  out.insert_or_assign("parameter", std::move(out_params));
  if (has_cal) {
    toml::array out_cal;
    int ci = 0;
    for (auto& e : *const_cast<toml::node*>(cn)->as_array()) {
      ++ci;
      toml::table cout;
      Reader r(e.as_table(), &cout, "calibration[" + std::to_string(ci) + "]", path);
      const std::string file = r.Str("file", std::nullopt);
      r.Done();
      CalibrationDraw d;
      d.file = (fs::path(file).is_absolute() ? fs::path(file) : base / file).lexically_normal().string();
      d.line = static_cast<int>(e.source().begin.line);
      cout.insert_or_assign("file", d.file);
      const std::string where = path + ":" + std::to_string(d.line) + ": calibration[" + std::to_string(ci) + "]";
      if (!fs::is_regular_file(d.file))
        throw InputError(where + ": file = \"" + file + "\": not found (looked for " + d.file +
                         "); make it with haulsim calibrate");
      std::vector<std::string> names, paths, units;
      std::vector<double> value, se, lo, hi, cov;
      try {
        H5File f(d.file, H5File::Mode::kRead);
        if (f.ReadAttrString("/", "kind") != "calibration") throw InputError("not a calibration file");
        names = f.ReadStrings("/parameters/name");
        paths = f.ReadStrings("/parameters/path");
        value = f.ReadVector("/parameters/value");
        se = f.ReadVector("/parameters/std_error");
        lo = f.ReadVector("/parameters/min");
        hi = f.ReadVector("/parameters/max");
        cov = f.ReadVector("/covariance");
      } catch (const std::exception& err) {
        throw InputError(where + ": " + d.file + " is not a readable haulsim calibrate output: " + err.what());
      }
      const std::size_t P = names.size();
      std::vector<std::size_t> drawn;
      for (std::size_t k = 0; k < P; ++k) {
        std::vector<std::string> ps;
        std::stringstream ss(paths[k]);
        for (std::string q; std::getline(ss, q, ';');) ps.push_back(q);
        if (std::isfinite(se[k]) && se[k] > 0.0) {
          drawn.push_back(k);
          ParameterSpec p;
          p.path = ps[0];
          p.more_paths.assign(ps.begin() + 1, ps.end());
          p.name = names[k];
          p.line = d.line;
          p.units = "(the fit's unit)";
          p.dist.kind = "calibration";
          p.dist.mean = value[k];
          p.dist.std = se[k];
          p.dist.min = lo[k];
          p.dist.max = hi[k];
          p.calibration = static_cast<int>(st.calibrations.size());
          p.calibration_index = static_cast<int>(d.names.size());
          d.names.push_back(names[k]);
          d.mean.push_back(value[k]);
          d.lower.push_back(lo[k]);
          d.upper.push_back(hi[k]);
          st.parameters.push_back(p);
        } else {
          // no standard error: held at the fitted value
          char buf[64];
          std::snprintf(buf, sizeof buf, "%.17g", value[k]);
          for (const std::string& q : ps) st.scenario_overrides.push_back(q + "=" + buf);
        }
      }
      for (std::size_t a : drawn)
        for (std::size_t b : drawn) d.covariance.push_back(cov[a * P + b]);
      if (drawn.empty()) throw InputError(where + ": " + d.file + " has no fitted value with a standard error to draw");
      st.calibrations.push_back(std::move(d));
      out_cal.push_back(std::move(cout));
    }
    out.insert_or_assign("calibration", std::move(out_cal));
  }

  // parameter names are /design column names and must tell the columns apart
  for (std::size_t i = 0; i < st.parameters.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (st.parameters[i].name == st.parameters[j].name) {
        const ParameterSpec& a = st.parameters[j];
        const ParameterSpec& b = st.parameters[i];
        throw InputError(path + (b.line > 0 ? ":" + std::to_string(b.line) : "") + ": parameter[" + std::to_string(i + 1) +
                         "] name = \"" + b.name + "\" is already the name of parameter[" + std::to_string(j + 1) + "]" +
                         (a.line > 0 ? " (line " + std::to_string(a.line) + ")" : "") +
                         "; names must be unique (give each [[parameter]] its own name)");
      }

  // design checks that need the counts
  const int P = static_cast<int>(st.parameters.size());
  if (st.method == "saltelli" && (st.samples & (st.samples - 1)) != 0) {
    int lo = 1;
    while (lo * 2 <= st.samples) lo *= 2;
    top.Fail(top.Node("samples"), "samples",
             "= " + std::to_string(st.samples) + ": the saltelli design needs a power of two base samples (use " +
                 std::to_string(lo) + " or " + std::to_string(lo * 2) + "); it then runs samples x (P + 2) = " +
                 std::to_string(lo * (P + 2)) + " or " + std::to_string(lo * 2 * (P + 2)) + " trips");
  }
  if ((st.method == "sobol" || st.method == "saltelli") && P * (st.method == "saltelli" ? 2 : 1) > 32)
    top.Fail(nullptr, "design", "\"" + st.method + "\" supports at most 32 Sobol dimensions");
  top.Done();

  // the parameters are checked against the base scenario and the parameter table
  // when the run plan is made (sweep/plan.cc), before any run
  std::ostringstream os;
  EmitTable(os, out, "");
  st.resolved_toml = os.str();
  return st;
}

}  // namespace haulsim::io
