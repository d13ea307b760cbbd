#include "io/calibration_spec.h"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "io/input_error.h"
#include "io/toml_reader.h"

namespace haulsim::io {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> Strings(Reader& r, const std::string& key, bool required) {
  std::vector<std::string> out;
  const toml::node* n = r.Node(key);
  r.Ignore(key);
  if (!n) {
    if (required) r.Fail(nullptr, key, "is required (an array of strings)");
    r.Put(key, toml::array{});
    return out;
  }
  if (n->is_string()) {
    out.push_back(*n->value<std::string>());
  } else if (n->is_array()) {
    for (const auto& e : *n->as_array()) {
      if (!e.is_string()) r.Fail(n, key, "must be an array of strings");
      out.push_back(*e.value<std::string>());
    }
  } else {
    r.Fail(n, key, "must be a string or an array of strings");
  }
  toml::array arr;
  for (const std::string& s : out) arr.push_back(s);
  r.Put(key, std::move(arr));
  return out;
}

}  // namespace

CalibrationSpec LoadCalibration(const std::string& path) {
  CalibrationSpec c;
  c.path = path;
  c.text = ReadText(path);
  toml::table root = ParseTomlText(c.text, path);
  const fs::path base = fs::absolute(path).parent_path();
  auto resolve = [&](const std::string& f) {
    return (fs::path(f).is_absolute() ? fs::path(f) : base / f).lexically_normal().string();
  };
  toml::table out;
  Reader top(&root, &out, "", path);
  c.title = top.Str("title", "");
  top.Str("description", "");
  c.model = top.Str("model", std::nullopt, {"draft_gear", "air_brake"});
  const std::string camp = top.Str("campaign", std::nullopt);
  c.campaign = resolve(camp);
  if (!fs::is_directory(c.campaign))
    top.Fail(top.Node("campaign"), "campaign", "= \"" + camp + "\": campaign folder not found (looked for " + c.campaign + ")");
  out.insert_or_assign("campaign", c.campaign);
  const std::string scen = top.Str("scenario", std::nullopt);
  c.scenario = resolve(scen);
  if (!fs::is_regular_file(c.scenario))
    top.Fail(top.Node("scenario"), "scenario", "= \"" + scen + "\": file not found (looked for " + c.scenario + ")");
  out.insert_or_assign("scenario", c.scenario);
  c.fixed = Strings(top, "fixed", false);
  c.fit = Strings(top, "fit", true);
  c.validate = Strings(top, "validate", false);
  if (c.fit.empty()) top.Fail(top.Node("fit"), "fit", "must name at least one test of the campaign");
  for (const std::string& v : c.validate)
    for (const std::string& f : c.fit)
      if (v == f)
        top.Fail(top.Node("validate"), "validate", "names \"" + v + "\", which is also in fit (a held-out test must not be fitted)");
  c.residual = top.Str("residual", "histories", {"histories", "force", "force_deflection"});
  if (c.model == "air_brake" && c.residual != "histories")
    top.Fail(top.Node("residual"), "residual", "= \"" + c.residual + "\" applies to impact tests; model = \"air_brake\" uses \"histories\"");
  c.loss = top.Str("loss", "huber", {"trivial", "huber", "soft_l1", "cauchy"});
  c.loss_scale = top.Num("loss_scale", 3.0, 0, 1e6, "(noise standard deviations)", true);
  c.starts = top.Int("starts", 8, 1, 4096);
  c.seed = static_cast<std::uint64_t>(top.Int("seed", 1, 0, 2000000000));
  c.max_iterations = top.Int("max_iterations", 60, 1, 100000);
  c.diff_step = top.Num("diff_step", 1e-4, 0, 0.1, "(fraction of each parameter's range)", true);
  c.derivatives = top.Str("derivatives", "central", {"central", "forward"});
  c.integration = top.Str("integration", "fixed", {"fixed", "adaptive"});
  c.time_step_s = top.Num("time_step_s", 1e-4, 0, 0.01, "s", true);
  c.threads = top.Int("threads", 0, 0, 1024);

  const toml::node* pn = top.Node("parameter");
  top.Ignore("parameter");
  if (!pn || !pn->is_array_of_tables() || pn->as_array()->empty())
    top.Fail(pn, "parameter", "needs at least one [[parameter]] table (path or paths, start, and optionally min and max)");
  toml::array out_params;
  int idx = 0;
  std::set<std::string> seen_paths;
  for (auto& e : *const_cast<toml::node*>(pn)->as_array()) {
    ++idx;
    toml::table* t = e.as_table();
    toml::table pout;
    Reader r(t, &pout, "parameter[" + std::to_string(idx) + "]", path);
    FitParameterSpec p;
    p.line = static_cast<int>(t->source().begin.line);
    if (r.Has("path") == r.Has("paths"))
      r.Fail(t, "", "needs exactly one of path (one value) or paths (several values set together)");
    if (r.Has("path")) {
      p.paths.push_back(r.Str("path", std::nullopt));
      r.Ignore("paths");
    } else {
      p.paths = Strings(r, "paths", true);
      r.Ignore("path");
      if (p.paths.empty()) r.Fail(r.Node("paths"), "paths", "must list at least one path");
    }
    for (const std::string& q : p.paths)
      if (!seen_paths.insert(q).second) r.Fail(t, "", "sets " + q + ", which another parameter also sets");
    p.name = r.Str("name", p.paths[0]);
    p.start = r.Num("start", std::nullopt, -1e300, 1e300, "(in the path's unit)");
    p.min = r.Has("min") ? r.Num("min", std::nullopt, -1e300, 1e300, "") : NAN;
    p.max = r.Has("max") ? r.Num("max", std::nullopt, -1e300, 1e300, "") : NAN;
    if (!r.Has("min")) r.Ignore("min");
    if (!r.Has("max")) r.Ignore("max");
    if (std::isfinite(p.min) && std::isfinite(p.max) && !(p.min < p.max)) {
      std::ostringstream os;
      os << "min = " << p.min << " is not below max = " << p.max << " (bounds need min < max)";
      r.Fail(r.Node("min"), "", os.str());
    }
    r.Done();
    c.parameters.push_back(p);
    out_params.push_back(std::move(pout));
  }
  out.insert_or_assign("parameter", std::move(out_params));
  top.Done();
  std::ostringstream os;
  EmitTable(os, out, "");
  c.resolved_toml = os.str();
  return c;
}

}  // namespace haulsim::io
