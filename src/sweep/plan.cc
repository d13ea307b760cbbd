// Run plans: designs mapped to parameter values, and each run's model.
#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <sstream>

#include "engine/units.h"
#include "io/input_error.h"
#include "io/hdf5_file.h"
#include "io/parameters.h"
#include "io/scenario.h"
#include "io/toml_reader.h"
#include "sweep/rng.h"
#include "sweep/sweep.h"

namespace haulsim::sweep {
namespace fs = std::filesystem;
namespace {

Distribution ToDistribution(const io::DistributionSpec& d) {
  Distribution out;
  out.min = d.min;
  out.max = d.max;
  out.mean = d.mean;
  out.std = d.std;
  out.mu = d.mu;
  out.sigma = d.sigma;
  out.values = d.values;
  out.weights = d.weights;
  if (d.kind == "normal") out.kind = DistributionKind::kNormal;
  // a calibration's marginal (the joint draw replaces it, see JointCalibrationDraws)
  else if (d.kind == "truncated_normal" || d.kind == "calibration") out.kind = DistributionKind::kTruncatedNormal;
  else if (d.kind == "lognormal") out.kind = DistributionKind::kLogNormal;
  else if (d.kind == "discrete") out.kind = DistributionKind::kDiscrete;
  else out.kind = DistributionKind::kUniform;
  return out;
}

std::string Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// per-element parameters: the draws of run k for parameter p (one per element)
double ElementValue(const RunPlan& plan, std::size_t k, std::size_t p, std::size_t element) {
  CounterRng e(plan.study.seed ^ 0x9e37ULL, k * 65536 + element, 1000 + p);
  return plan.dists[p].Quantile(e.Uniform());
}

std::string Show(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// "studies/x.toml: parameter[2] (slack) draft_gears.MT2.slack_mm"
std::string Where(const io::StudySpec& st, std::size_t p) {
  const io::ParameterSpec& ps = st.parameters[p];
  std::string w = st.path + (ps.line > 0 ? ":" + std::to_string(ps.line) : "") + ": parameter[" + std::to_string(p + 1) + "]";
  if (ps.name != ps.path) w += " (" + ps.name + ")";
  return w + " " + ps.path;
}

// The values a distribution can take, as [lo, hi] (lo > hi: none), and whether it is
// unbounded on either side.
struct Support {
  double lo, hi;
  bool unbounded_below = false, unbounded_above = false;
};
Support SupportOf(const io::DistributionSpec& d) {
  if (d.kind == "uniform" || d.kind == "truncated_normal" || d.kind == "calibration") return {d.min, d.max};
  if (d.kind == "normal") return {-INFINITY, INFINITY, true, true};
  if (d.kind == "lognormal") return {0.0, INFINITY, false, true};
  Support s{INFINITY, -INFINITY};
  for (double v : d.values) {
    s.lo = std::min(s.lo, v);
    s.hi = std::max(s.hi, v);
  }
  return s;
}

// A study is checked against the parameter table before any run: each parameter is a
// binding of the base scenario, at a scope it has, and every value its distribution
// can take lies in the binding's range.
void CheckParameter(const io::StudySpec& st, std::size_t p, const TrainModel& nominal, const io::ParameterRef& ref) {
  const io::ParameterSpec& ps = st.parameters[p];
  const io::Binding& b = *ref.binding;
  const std::string where = Where(st, p);
  if (ps.per == "connection" && b.owner != io::Owner::kConnection)
    throw io::InputError(where + ": per = \"connection\" needs a per-connection value (a draft_gears.<gear>.* path); " +
                         b.Pattern() + " has scopes: " + b.ScopesText());
  if (ps.per == "vehicle" && b.owner != io::Owner::kVehicle)
    throw io::InputError(where + ": per = \"vehicle\" needs a per-vehicle value (a vehicle_types.<type>.* path); " +
                         b.Pattern() + " has scopes: " + b.ScopesText());
  if (ps.per != "all" && io::ParameterElements(nominal, ref).empty())
    throw io::InputError(where + ": per = \"" + ps.per + "\": no " + ps.per + " of the base scenario's train uses '" +
                         ref.element + "'");
  const io::DistributionSpec& d = ps.dist;
  const Support s = SupportOf(d);
  if (s.unbounded_below || s.unbounded_above) {
    throw io::InputError(where + ": a " + d.kind + " distribution reaches " +
                         (s.unbounded_below ? "-infinity" : "+infinity") + ", outside the allowed range " + b.RangeText() +
                         "; use distribution = \"truncated_normal\" with min and max inside that range");
  }
  for (double v : {s.lo, s.hi}) {
    if (!b.InRange(v)) {
      std::string shown = d.kind == "discrete" ? "the value " + Show(v) : (v == s.lo ? "min = " : "max = ") + Show(v);
      throw io::InputError(where + ": " + shown + " is not allowed: must be in " + b.RangeText() +
                           (d.kind == "discrete" ? "" : " (the whole support of the " + d.kind + " distribution must lie inside it)"));
    }
  }
  if (b.integer && d.kind != "discrete")
    throw io::InputError(where + ": " + b.Pattern() + " takes whole numbers: use distribution = \"discrete\" with values");
  if (b.integer)
    for (double v : d.values)
      if (!b.InRange(v)) throw io::InputError(where + ": the value " + Show(v) + " is not allowed: must be in " + b.RangeText());
}

// Joint draws of a calibration's values: the multivariate normal of the fitted means
// and covariance, truncated to the fit's bounds, as a deterministic map of the
// design's unit-interval points u (one per value). Sequential conditioning on the
// Cholesky factor L (the GHK construction): value i is mu_i + sum_{j<=i} L_ij z_j with
// z_i drawn from a standard normal truncated so that value i stays inside its bounds
// given z_1..z_{i-1}; z_i = Phi^-1(Phi(a) + u_i (Phi(b) - Phi(a))). With no bound
// active this is exactly the multivariate normal; with bounds it is the GHK
// importance distribution, close to the truncated normal when truncation is rare.
std::vector<double> JointCalibrationDraw(const io::CalibrationDraw& c, const std::vector<double>& u) {
  const std::size_t n = c.names.size();
  std::vector<double> L(n * n, 0.0);  // Cholesky factor of the covariance
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j <= i; ++j) {
      double v = c.covariance[i * n + j];
      for (std::size_t k = 0; k < j; ++k) v -= L[i * n + k] * L[j * n + k];
      if (i == j) {
        L[i * n + i] = v > 0.0 ? std::sqrt(v) : 0.0;
      } else {
        L[i * n + j] = L[j * n + j] > 0.0 ? v / L[j * n + j] : 0.0;
      }
    }
  }
  std::vector<double> z(n, 0.0), x(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    double m = c.mean[i];
    for (std::size_t j = 0; j < i; ++j) m += L[i * n + j] * z[j];
    const double lii = L[i * n + i];
    if (!(lii > 0.0)) {
      x[i] = std::clamp(m, c.lower[i], c.upper[i]);
      continue;
    }
    const double pa = NormalCdf((c.lower[i] - m) / lii), pb = NormalCdf((c.upper[i] - m) / lii);
    const double p = std::clamp(pa + std::clamp(u[i], 1e-12, 1.0 - 1e-12) * (pb - pa), 1e-300, 1.0 - 1e-16);
    z[i] = NormalQuantile(p);
    x[i] = std::clamp(m + lii * z[i], c.lower[i], c.upper[i]);
  }
  return x;
}

}  // namespace

RunPlan MakePlan(const io::StudySpec& study, const std::string* base_resolved) {
  RunPlan plan;
  plan.study = study;
  io::RouteCache routes;  // the route file is read once for every nominal model
  if (base_resolved) {
    plan.base_resolved = *base_resolved;
  } else {
    plan.base_resolved =
        io::LoadScenario(study.scenario_path, io::ScenarioOptions{study.scenario_overrides, &routes}).resolved_toml;
  }
  const int P = static_cast<int>(study.parameters.size());
  for (int p = 0; p < P; ++p)
    if (study.parameters[p].categorical()) plan.layout_param = p;
  // one nominal model per layout (or the base scenario's): runs copy it and set values
  auto load_nominal = [&](const std::vector<std::string>& overrides) {
    return io::LoadScenarioText(plan.base_resolved, study.scenario_path, io::ScenarioOptions{overrides, &routes}).model;
  };
  if (plan.layout_param >= 0) {
    const io::ParameterSpec& lp = study.parameters[plan.layout_param];
    for (const std::string& lay : lp.layouts) {
      try {
        plan.nominal.push_back(load_nominal({"consist.layout=\"" + lay + "\""}));
      } catch (const io::InputError& err) {
        throw io::InputError(Where(study, static_cast<std::size_t>(plan.layout_param)) + ": layout \"" + lay +
                             "\" does not load in the base scenario " + study.scenario_path + ": " + err.what());
      }
    }
  } else {
    plan.nominal.push_back(load_nominal({}));
  }
  // every parameter is a binding of the table, checked before any run
  plan.refs.resize(P);
  plan.more_refs.resize(P);
  for (int p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = study.parameters[p];
    if (ps.categorical()) continue;
    try {
      plan.refs[p] = io::ResolveParameter(plan.nominal[0], ps.path);
      for (const std::string& more : ps.more_paths) plan.more_refs[p].push_back(io::ResolveParameter(plan.nominal[0], more));
    } catch (const io::InputError& err) {
      throw io::InputError(Where(study, static_cast<std::size_t>(p)) + ": " + err.what());
    }
    for (const TrainModel& nm : plan.nominal) CheckParameter(study, static_cast<std::size_t>(p), nm, plan.refs[p]);
  }
  plan.elements.assign(plan.nominal.size(), std::vector<std::vector<std::size_t>>(P));
  for (std::size_t l = 0; l < plan.nominal.size(); ++l)
    for (int p = 0; p < P; ++p)
      if (!study.parameters[p].categorical() && study.parameters[p].per != "all")
        plan.elements[l][p] = io::ParameterElements(plan.nominal[l], plan.refs[p]);

  DesignSpec& s = plan.spec;
  s.seed = study.seed;
  s.samples = study.samples;
  s.morris_levels = study.morris_levels;
  const std::string& m = study.method;
  s.method = m == "grid" ? DesignMethod::kGrid
             : m == "lhs" ? DesignMethod::kLhs
             : m == "sobol" ? DesignMethod::kSobol
             : m == "saltelli" ? DesignMethod::kSaltelli
             : m == "morris" ? DesignMethod::kMorris
                             : DesignMethod::kMonteCarlo;
  for (int p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = study.parameters[p];
    plan.dists.push_back(ToDistribution(ps.dist));
    plan.names.push_back(ps.name + (ps.per != "all" ? " (mean over " + ps.per + "s)" : ""));
    // the unit of a column is its binding's unit in the file ("1" for plain numbers)
    plan.units.push_back(ps.categorical() || plan.refs[p].binding->unit.empty() ? "1" : plan.refs[p].binding->unit);
    const int levels = ps.dist.kind == "discrete" ? static_cast<int>(ps.dist.values.size())
                       : ps.dist.levels > 0       ? ps.dist.levels
                                                  : study.grid_levels;
    s.grid_levels.push_back(levels);
  }
  // the run count, checked before anything is allocated for it
  {
    std::size_t runs = 0;
    bool overflow = false;
    try {
      runs = DesignRows(s, P);
    } catch (const std::length_error&) {
      overflow = true;
    }
    if (overflow || runs > kMaxDesignRuns)
      throw io::InputError(study.path + ": design \"" + m + "\" has " + DesignRowsText(s, P) + " = " +
                           (overflow ? std::string("more than 1.8e19") : std::to_string(runs)) +
                           " runs; at most " + std::to_string(kMaxDesignRuns) +
                           " are allowed (lower grid_levels or the levels of a parameter, or samples)");
    if (runs == 0)
      throw io::InputError(study.path + ": design \"" + m + "\" has " + DesignRowsText(s, P) + " = 0 runs");
  }
  try {
    plan.design = BuildDesign(s, P);
  } catch (const std::exception& e) {
    throw io::InputError(study.path + ": design \"" + m + "\": " + e.what());
  }
  plan.rows = plan.design.rows();
  plan.values.assign(plan.rows * P, 0.0);
  for (std::size_t r = 0; r < plan.rows; ++r) {
    for (int p = 0; p < P; ++p) {
      double v;
      if (s.method == DesignMethod::kGrid) {
        v = plan.dists[p].Level(plan.design.grid_index[r][p], s.grid_levels[p]);
      } else {
        double u = plan.design.at(r, p);
        // Morris points lie on the grid {0, 1/(L-1), ..., 1}: for distributions without
        // bounds they map to the quantiles of the level centres, (k + 1/2) / L
        if (s.method == DesignMethod::kMorris && plan.dists[p].kind != DistributionKind::kUniform) {
          const double L = s.morris_levels;
          u = (u * (L - 1.0) + 0.5) / L;
        }
        v = plan.dists[p].Quantile(std::clamp(u, 1e-12, 1.0 - 1e-12));
      }
      plan.values[r * P + p] = v;
    }
  }
  // values drawn from a calibration: jointly, from the same unit-interval points
  for (std::size_t g = 0; g < study.calibrations.size(); ++g) {
    const io::CalibrationDraw& c = study.calibrations[g];
    std::vector<int> cols(c.names.size(), -1);
    for (int p = 0; p < P; ++p)
      if (study.parameters[p].calibration == static_cast<int>(g)) cols[study.parameters[p].calibration_index] = p;
    std::vector<double> u(cols.size());
    for (std::size_t r = 0; r < plan.rows; ++r) {
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const int p = cols[i];
        u[i] = s.method == DesignMethod::kGrid ? (plan.design.grid_index[r][p] + 0.5) / s.grid_levels[p]
                                               : plan.design.at(r, p);
      }
      const std::vector<double> x = JointCalibrationDraw(c, u);
      for (std::size_t i = 0; i < cols.size(); ++i) plan.values[r * P + cols[i]] = x[i];
    }
  }
  std::string id = study.text + "\n#seed " + std::to_string(study.seed);
  for (const std::string& o : study.overrides) id += "\n#set " + o;
  id += "\n#base\n" + plan.base_resolved;  // an edited base scenario is another study
  for (const io::CalibrationDraw& c : study.calibrations) {  // so is a refitted calibration
    std::ostringstream os;
    os.precision(17);
    os << "\n#calibration " << c.file;
    for (double v : c.mean) os << " " << v;
    for (double v : c.covariance) os << " " << v;
    id += os.str();
  }
  plan.hash = Fnv1a(id);
  // per-element parameters: their design column holds the mean of the run's draws
  for (int p = 0; p < P; ++p) {
    if (study.parameters[p].per == "all") continue;
    for (std::size_t r = 0; r < plan.rows; ++r) {
      const std::vector<std::size_t>& el = plan.elements[plan.LayoutOf(r)][p];
      double sum = 0.0;
      for (std::size_t e : el) sum += ElementValue(plan, r, static_cast<std::size_t>(p), e);
      plan.values[r * P + p] = el.empty() ? 0.0 : sum / static_cast<double>(el.size());
    }
  }
  // rules that tie values together (mu < tan(wedge angle), reductions below the pipe
  // pressure, ...): each parameter at each end of its support, the others nominal
  for (int p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = study.parameters[p];
    if (ps.categorical()) continue;
    const Support sp = SupportOf(ps.dist);
    for (double v : {sp.lo, sp.hi}) {
      for (const TrainModel& nm : plan.nominal) {
        TrainModel t = nm;
        if (ps.per == "all") {
          io::SetParameter(t, plan.refs[p], v);
          for (const io::ParameterRef& more : plan.more_refs[p]) io::SetParameter(t, more, v);
        } else {
          for (std::size_t e : io::ParameterElements(t, plan.refs[p])) io::SetElementParameter(t, plan.refs[p], e, v);
        }
        io::FinishParameters(t);
        const std::vector<io::RuleViolation> bad = io::CheckRules(t, true);
        if (!bad.empty())
          throw io::InputError(Where(study, static_cast<std::size_t>(p)) + " = " + Show(v) + " (an end of its " +
                               ps.dist.kind + " distribution) breaks a rule: " + bad[0].path +
                               (bad[0].element.empty() ? "" : " (" + bad[0].element + ")") + " " + bad[0].message);
        try {
          Validate(t);
        } catch (const ModelError& e) {
          throw io::InputError(Where(study, static_cast<std::size_t>(p)) + " = " + Show(v) + " (an end of its " +
                               ps.dist.kind + " distribution) makes an invalid model: " + e.what());
        }
      }
    }
  }
  return plan;
}

TrainModel BuildRunModel(const RunPlan& plan, std::size_t k, std::vector<double>* element_means) {
  const std::size_t P = plan.P();
  const std::size_t layout = plan.LayoutOf(k);
  TrainModel m = plan.nominal[layout];
  if (element_means) element_means->assign(P, 0.0);
  // whole-train and type values first, then per-element draws (which override them)
  for (std::size_t p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = plan.study.parameters[p];
    if (ps.categorical() || ps.per != "all") continue;
    io::SetParameter(m, plan.refs[p], plan.values[k * P + p]);
    for (const io::ParameterRef& more : plan.more_refs[p]) io::SetParameter(m, more, plan.values[k * P + p]);
  }
  for (std::size_t p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = plan.study.parameters[p];
    if (ps.categorical() || ps.per == "all") continue;
    double sum = 0.0;
    const std::vector<std::size_t>& el = plan.elements[layout][p];
    for (std::size_t e : el) {
      const double v = ElementValue(plan, k, p, e);
      io::SetElementParameter(m, plan.refs[p], e, v);
      sum += v;
    }
    if (element_means) (*element_means)[p] = el.empty() ? 0.0 : sum / static_cast<double>(el.size());
  }
  io::FinishParameters(m);
  if (const std::vector<io::RuleViolation> bad = io::CheckRules(m, true); !bad.empty())
    throw io::InputError("invalid parameters: " + bad[0].path + (bad[0].element.empty() ? "" : " (" + bad[0].element + ")") +
                         " " + bad[0].message);
  try {
    Validate(m);
  } catch (const ModelError& e) {
    throw io::InputError(std::string("invalid parameters: ") + e.what());
  }
  return m;
}

double OutputValue(const TripResult& r, const std::string& n) { return io::OutputValue(r, n); }

RunResult ExecuteRun(const RunPlan& plan, std::size_t k) {
  RunResult out;
  out.run = k;
  out.outputs.assign(plan.study.outputs.size(), NAN);
  try {
    const TrainModel m = BuildRunModel(plan, k);
    const TripResult r = RunTrip(m);
    if (r.status == TripStatus::kDiverged) {
      out.status = -1;
      out.message = r.message;
      return out;
    }
    for (std::size_t o = 0; o < plan.study.outputs.size(); ++o) out.outputs[o] = OutputValue(r, plan.study.outputs[o]);
    for (double v : out.outputs) {
      if (!std::isfinite(v)) {
        out.status = -1;
        out.message = "a result is not a finite number";
        return out;
      }
    }
    out.status = 1;
  } catch (const std::exception& e) {
    out.status = -1;
    out.message = e.what();
  }
  return out;
}

void CheckSweepFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw io::InputError(path + ": is a directory, not a sweep file");
  if (!fs::is_regular_file(path, ec)) throw io::InputError(path + ": file not found");
  const std::string kind = io::TomlFileKind(path);
  if (kind != "hdf5") {
    std::string hint;
    if (kind == "study") hint = " (it is a study file: run it with `haulsim sweep " + path + " -o OUT.h5`)";
    if (kind == "scenario") hint = " (it is a scenario file: run it with `haulsim run " + path + " -o OUT.h5`)";
    if (kind == "calibration") hint = " (it is a calibration file: run it with `haulsim calibrate`)";
    throw io::InputError(path + ": this is not a sweep file: not an HDF5 file" + hint +
                         "; a sweep file is what `haulsim sweep STUDY.toml -o OUT.h5` writes");
  }
  bool design = false, status = false, history = false;
  try {
    io::H5File f(path, io::H5File::Mode::kRead);
    design = f.Exists("/design/values");
    status = f.Exists("/runs/status");
    history = f.Exists("/history/time");
  } catch (const io::Hdf5Error& e) {
    throw io::InputError(path + ": cannot open it as a sweep file: " + e.what());
  }
  if (!design || !status)
    throw io::InputError(path + ": this is not a sweep file" +
                         (history ? std::string(": it is a trip file (from `haulsim run`), which has /history but no "
                                                "/design/values and /runs/status")
                                  : std::string(": it has no /design/values and /runs/status")) +
                         "; a sweep file is what `haulsim sweep STUDY.toml -o OUT.h5` writes");
}

RunPlan PlanFromSweepFile(const std::string& sweep_path) {
  CheckSweepFile(sweep_path);
  io::H5File f(sweep_path, io::H5File::Mode::kRead);
  const std::string text = f.ReadAttrString("/", "study_toml");
  const std::string spath = f.ReadAttrString("/", "study_path");
  const std::string base = f.ReadAttrString("/", "scenario_resolved_toml");
  std::vector<std::string> overrides;
  for (const std::string& o : f.ReadAttrStrings("/", "study_overrides")) overrides.push_back(o);
  io::StudySpec study = io::LoadStudyText(text, spath, overrides);
  return MakePlan(study, &base);  // what the sweep ran, even if the files changed since
}

}  // namespace haulsim::sweep
