#include "calibration/fit_file.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "io/csv.h"
#include "io/hdf5_file.h"
#include "io/toml_reader.h"
#include "io/trip_file.h"

namespace haulsim::calibration {
namespace fs = std::filesystem;

namespace {

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const std::string& e : v) s += (s.empty() ? "" : sep) + e;
  return s;
}

}  // namespace

std::string ParamsFileName(const std::string& fit_path) {
  std::string stem = fit_path;
  if (stem.size() > 3 && stem.compare(stem.size() - 3, 3, ".h5") == 0) stem.resize(stem.size() - 3);
  return stem + ".params.toml";
}

void WriteFitFile(const std::string& path, const io::CalibrationSpec& spec, const FitResult& r,
                  const std::vector<const TestModel*>& tests) {
  const std::string partial = path + ".partial";
  try {
    io::H5File f(partial, io::H5File::Mode::kCreate);
    const std::size_t P = r.params.size();
    f.SetAttr("/", "haulsim_version", HAULSIM_VERSION);
    f.SetAttr("/", "created_utc", io::UtcNowIso());
    f.SetAttr("/", "kind", "calibration");
    f.SetAttr("/", "model", spec.model);
    f.SetAttr("/", "calibration_toml", spec.text);
    f.SetAttr("/", "calibration_resolved_toml", spec.resolved_toml);
    f.SetAttr("/", "calibration_path", fs::absolute(spec.path).string());
    f.SetAttr("/", "campaign", spec.campaign);
    f.SetAttr("/", "options", r.options);
    f.SetAttr("/", "solver_summary", r.summary);
    f.SetAttr("/", "residual", spec.residual);
    f.SetAttr("/", "loss", spec.loss);
    // fitted values
    std::vector<std::string> names, paths, units;
    std::vector<double> start, lo, hi;
    std::vector<std::int64_t> bound, ident;
    for (std::size_t p = 0; p < P; ++p) {
      const FitParameter& fp = r.params[p];
      names.push_back(fp.name);
      paths.push_back(Join(fp.paths, ";"));
      units.push_back(fp.unit.empty() ? "1" : fp.unit);
      start.push_back(fp.start);
      lo.push_back(fp.min);
      hi.push_back(fp.max);
      bound.push_back(r.at_bound[p]);
      ident.push_back(r.identifiable[p]);
    }
    f.WriteStrings("/parameters/name", names, "1");
    f.WriteStrings("/parameters/path", paths, "1");
    f.SetAttr("/parameters/path", "meaning", "parameter-table paths set to the value, separated by ';'");
    f.WriteStrings("/parameters/unit", units, "1");
    f.WriteVector("/parameters/value", r.value, "mixed (see /parameters/unit)");
    f.WriteVector("/parameters/std_error", r.std_error, "mixed (see /parameters/unit)");
    f.SetAttr("/parameters/std_error", "meaning", "NaN: at a bound or not identifiable (see /fit notes)");
    f.WriteVector("/parameters/start", start, "mixed (see /parameters/unit)");
    f.WriteVector("/parameters/min", lo, "mixed (see /parameters/unit)");
    f.WriteVector("/parameters/max", hi, "mixed (see /parameters/unit)");
    f.WriteVectorInt("/parameters/at_bound", bound, "1");
    f.SetAttr("/parameters/at_bound", "meaning", "-1 at min, +1 at max, 0 inside");
    f.WriteVectorInt("/parameters/identifiable", ident, "1");
    f.WriteMatrix("/covariance", P, P, r.covariance, "products of the parameter units");
    f.WriteMatrix("/correlation", P, P, r.correlation, "1");
    f.WriteStrings("/fit/notes", r.notes.empty() ? std::vector<std::string>{""} : r.notes, "1");
    f.WriteScalar("/fit/chi2", r.chi2, "1");
    f.WriteScalar("/fit/chi2_reduced", r.chi2_reduced, "1");
    f.WriteScalarInt("/fit/residuals", static_cast<std::int64_t>(r.residuals), "1");
    f.WriteScalarInt("/fit/best_start", r.best, "1");
    f.WriteScalar("/fit/wall_time", r.wall_s, "s");
    f.WriteVector("/fit/jacobian_singular_values", r.singular_values, "1");
    // starts
    const std::size_t S = r.starts.size();
    std::vector<double> s0, s1, cost;
    std::vector<std::int64_t> it, usable;
    std::vector<std::string> term;
    for (const StartResult& s : r.starts) {
      s0.insert(s0.end(), s.start.begin(), s.start.end());
      s1.insert(s1.end(), s.value.begin(), s.value.end());
      cost.push_back(s.cost);
      it.push_back(s.iterations);
      usable.push_back(s.usable);
      term.push_back(s.termination);
    }
    f.WriteMatrix("/starts/start", S, P, s0, "mixed (see /parameters/unit)");
    f.WriteMatrix("/starts/value", S, P, s1, "mixed (see /parameters/unit)");
    f.WriteVector("/starts/cost", cost, "1");
    f.WriteVectorInt("/starts/iterations", it, "1");
    f.WriteVectorInt("/starts/usable", usable, "1");
    f.WriteStrings("/starts/termination", term, "1");
    // per test: measured, fitted, residual (in noise standard deviations)
    std::size_t mi = 0;
    for (std::size_t t = 0; t < tests.size(); ++t) {
      const TestModel& tm = *tests[t];
      const io::MeasuredTest& test = tm.test();
      const std::string g = "/tests/" + test.id;
      const std::size_t n = test.time_s.size();
      const bool held = std::find(spec.validate.begin(), spec.validate.end(), test.id) != spec.validate.end();
      f.WriteVector(g + "/time", test.time_s, "s");
      f.SetAttr(g, "role", held ? "held_out" : "fit");
      f.SetAttr(g, "metadata", test.meta_path);
      f.SetAttr(g, "type", test.type == io::TestType::kImpact ? "impact" : "brake_rig");
      std::vector<double> rmse, nrmse, pm, pf, pe;
      std::vector<std::string> chn;
      for (std::size_t u = 0; u < tm.used().size(); ++u) {
        const io::MeasuredChannel& ch = test.channels[tm.used()[u].channel];
        const std::vector<double> fitted(r.predictions[t].begin() + static_cast<std::ptrdiff_t>(u * n),
                                         r.predictions[t].begin() + static_cast<std::ptrdiff_t>((u + 1) * n));
        std::vector<double> res(n);
        for (std::size_t k = 0; k < n; ++k) res[k] = (fitted[k] - ch.values[k]) / tm.used()[u].sigma;
        f.WriteVector(g + "/measured/" + ch.name, ch.values, io::SiUnit(ch.quantity));
        f.SetAttr(g + "/measured/" + ch.name, "quantity", io::QuantityName(ch.quantity));
        f.SetAttr(g + "/measured/" + ch.name, "vehicle", static_cast<double>(ch.vehicle));
        f.WriteVector(g + "/fitted/" + ch.name, fitted, io::SiUnit(ch.quantity));
        f.WriteVector(g + "/residual/" + ch.name, res, "1");
        f.SetAttr(g + "/residual/" + ch.name, "meaning", "(fitted - measured) / sigma");
        f.SetAttr(g + "/residual/" + ch.name, "sigma", tm.used()[u].sigma);
        const ChannelMetrics& m = r.metrics[mi++];
        chn.push_back(ch.name);
        rmse.push_back(m.rmse);
        nrmse.push_back(m.nrmse);
        pm.push_back(m.peak_measured);
        pf.push_back(m.peak_fitted);
        pe.push_back(m.peak_error);
      }
      // the channels the residual did not use: measured only
      for (std::size_t c = 0; c < test.channels.size(); ++c) {
        bool used = false;
        for (const UsedChannel& u : tm.used()) used = used || u.channel == c;
        if (used) continue;
        const io::MeasuredChannel& ch = test.channels[c];
        f.WriteVector(g + "/measured/" + ch.name, ch.values, io::SiUnit(ch.quantity));
        f.SetAttr(g + "/measured/" + ch.name, "quantity", io::QuantityName(ch.quantity));
        f.SetAttr(g + "/measured/" + ch.name, "vehicle", static_cast<double>(ch.vehicle));
        f.SetAttr(g + "/measured/" + ch.name, "note", "not used by the residual: no fitted curve");
      }
      f.WriteStrings(g + "/metrics/channel", chn, "1");
      f.WriteVector(g + "/metrics/rmse", rmse, "SI unit of each channel");
      f.WriteVector(g + "/metrics/nrmse", nrmse, "1");
      f.WriteVector(g + "/metrics/peak_measured", pm, "SI unit of each channel");
      f.WriteVector(g + "/metrics/peak_fitted", pf, "SI unit of each channel");
      f.WriteVector(g + "/metrics/peak_error", pe, "1");
    }
    f.Flush();
  } catch (...) {
    fs::remove(partial);
    throw;
  }
  fs::rename(partial, path);
}

void WriteParamsToml(const std::string& path, const io::CalibrationSpec& spec, const FitResult& r) {
  toml::table root;
  for (std::size_t p = 0; p < r.params.size(); ++p) {
    for (const std::string& dotted : r.params[p].paths) {
      toml::table* t = &root;
      std::vector<std::string> parts;
      std::stringstream ss(dotted);
      for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
      for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        if (!t->get(parts[i])) t->insert_or_assign(parts[i], toml::table{});
        t = t->get(parts[i])->as_table();
      }
      t->insert_or_assign(parts.back(), r.value[p]);
    }
  }
  std::ostringstream os;
  os << "# Fitted by haulsim calibrate " << HAULSIM_VERSION << " from " << spec.path << "\n"
     << "# campaign " << spec.campaign << "; include this file in a scenario or a study's base scenario.\n";
  for (std::size_t p = 0; p < r.params.size(); ++p) {
    os << "#   " << r.params[p].name << " = " << r.value[p] << " " << r.params[p].unit;
    if (std::isfinite(r.std_error[p])) os << " (standard error " << r.std_error[p] << ")";
    else if (r.at_bound[p] != 0) os << " (at a bound)";
    else if (!r.identifiable[p]) os << " (not identifiable)";
    os << "\n";
  }
  io::EmitTable(os, root, "");
  io::WriteTextFile(path, os.str());
}

}  // namespace haulsim::calibration
