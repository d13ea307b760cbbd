// Run plans: designs mapped to parameter values, and each run's model.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

#include "engine/units.h"
#include "io/input_error.h"
#include "io/hdf5_file.h"
#include "io/scenario.h"
#include "sweep/rng.h"
#include "sweep/sweep.h"

namespace haulsim::sweep {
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
  else if (d.kind == "truncated_normal") out.kind = DistributionKind::kTruncatedNormal;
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

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// per-element parameters: the draws of run k for parameter p (one per element)
double ElementValue(const RunPlan& plan, std::size_t k, std::size_t p, std::size_t element) {
  CounterRng e(plan.study.seed ^ 0x9e37ULL, k * 65536 + element, 1000 + p);
  return plan.dists[p].Quantile(e.Uniform());
}

// Sets one per-element value on the model (paths checked by the study reader).
void ApplyElement(TrainModel& m, const std::string& path, std::size_t element, double v) {
  // draft_gears.<gear>.<key> or draft_gears.<gear>.<side>.<key>
  std::vector<std::string> parts;
  for (std::size_t a = 0, b; a <= path.size(); a = b + 1) {
    b = path.find('.', a);
    if (b == std::string::npos) b = path.size();
    parts.push_back(path.substr(a, b - a));
  }
  if (parts[0] == "vehicle_types") {
    const double ratio = m.inertia_kg[element] / m.mass_kg[element];
    m.mass_kg[element] = units::TonneToKg(v);
    m.inertia_kg[element] = m.mass_kg[element] * ratio;
    return;
  }
  DraftGearParams& g = m.connections[element];
  const std::string key = parts.back();
  auto side_apply = [&](GearSide& s) {
    if (key == "preload_kN") s.preload_N = units::KnToN(v);
    else if (key == "spring_force_full_kN") s.spring_force_full_N = units::KnToN(v);
    else if (key == "travel_mm") s.travel_m = units::MmToM(v);
    else if (key == "engagement_mm") s.engagement_m = units::MmToM(v);
    else if (key == "wedge_angle_deg") s.tan_wedge_angle = std::tan(units::DegToRad(v));
    else if (key == "mu_static") s.mu_static = v;
    else if (key == "mu_kinetic") s.mu_kinetic = v;
    else if (key == "limiting_stiffness_MN_per_m") s.limiting_stiffness_N_per_m = v * 1e6;
    else if (key == "spring_exponent") s.spring_exponent = v;
    else if (key == "stribeck_velocity_mps") s.stribeck_velocity_mps = v;
    else throw io::InputError("per-connection values are not supported for '" + path + "'");
  };
  if (key == "slack_mm") {
    const double total = g.draft.slack_m + g.buff.slack_m;
    const double f = total > 0.0 ? g.draft.slack_m / total : 0.5;
    g.draft.slack_m = units::MmToM(v) * f;
    g.buff.slack_m = units::MmToM(v) * (1.0 - f);
  } else if (key == "smoothing_velocity_mps") {
    g.smoothing_velocity_mps = v;
  } else if (parts.size() == 4 && parts[2] == "draft") {
    side_apply(g.draft);
  } else if (parts.size() == 4 && parts[2] == "buff") {
    side_apply(g.buff);
  } else {
    side_apply(g.draft);
    side_apply(g.buff);
  }
}

}  // namespace

RunPlan MakePlan(const io::StudySpec& study) {
  RunPlan plan;
  plan.study = study;
  plan.base_resolved = io::LoadScenario(study.scenario_path, io::ScenarioOptions{study.scenario_overrides}).resolved_toml;
  const int P = static_cast<int>(study.parameters.size());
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
    plan.units.push_back(ps.units);
    if (ps.categorical()) plan.layout_param = p;
    const int levels = ps.dist.kind == "discrete" ? static_cast<int>(ps.dist.values.size())
                       : ps.dist.levels > 0       ? ps.dist.levels
                                                  : study.grid_levels;
    s.grid_levels.push_back(levels);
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
  std::string id = study.text + "\n#seed " + std::to_string(study.seed);
  for (const std::string& o : study.overrides) id += "\n#set " + o;
  id += "\n#base\n" + plan.base_resolved;  // an edited base scenario is another study
  plan.hash = Fnv1a(id);
  // per-element parameters: their design column holds the mean of the run's draws.
  // The element count depends only on the layout, so one model per layout tells it.
  for (int p = 0; p < P; ++p) {
    if (study.parameters[p].per == "all") continue;
    std::map<int, std::vector<std::size_t>> elements_by_layout;  // layout index (or -1) -> elements
    for (std::size_t r = 0; r < plan.rows; ++r) {
      const int lay = plan.layout_param >= 0 ? static_cast<int>(plan.values[r * P + plan.layout_param]) : -1;
      auto it = elements_by_layout.find(lay);
      if (it == elements_by_layout.end()) {
        std::vector<std::size_t> elements;
        BuildRunModel(plan, r, nullptr, &elements, p);
        it = elements_by_layout.emplace(lay, std::move(elements)).first;
      }
      double sum = 0.0;
      for (std::size_t e : it->second) sum += ElementValue(plan, r, static_cast<std::size_t>(p), e);
      plan.values[r * P + p] = it->second.empty() ? 0.0 : sum / static_cast<double>(it->second.size());
    }
  }
  return plan;
}

TrainModel BuildRunModel(const RunPlan& plan, std::size_t k, std::vector<double>* element_means,
                         std::vector<std::size_t>* elements_of, int which) {
  const std::size_t P = plan.P();
  std::vector<std::string> overrides;
  for (std::size_t p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = plan.study.parameters[p];
    if (ps.per != "all") continue;
    const double v = plan.values[k * P + p];
    if (ps.categorical()) {
      overrides.push_back("consist.layout=\"" + ps.layouts[static_cast<std::size_t>(v)] + "\"");
    } else {
      overrides.push_back(ps.path + "=" + Exact(v));
    }
  }
  io::Scenario sc = io::LoadScenarioText(plan.base_resolved, plan.study.scenario_path, io::ScenarioOptions{overrides});
  TrainModel m = std::move(sc.model);
  if (element_means) element_means->assign(P, 0.0);
  for (std::size_t p = 0; p < P; ++p) {
    const io::ParameterSpec& ps = plan.study.parameters[p];
    if (ps.per == "all") continue;
    std::vector<std::size_t> elements;
    if (ps.per == "connection") {
      for (std::size_t i = 0; i < m.n_connections(); ++i) elements.push_back(i);
    } else {
      const std::string type = ps.path.substr(14, ps.path.size() - 14 - 7);  // vehicle_types.<t>.mass_t
      for (std::size_t i = 0; i < m.n_vehicles(); ++i)
        if (m.types[m.type_index[i]].name == type) elements.push_back(i);
    }
    if (elements_of) {  // only learning which elements a parameter draws
      if (static_cast<int>(p) == which) *elements_of = elements;
      continue;
    }
    double sum = 0.0;
    for (std::size_t e : elements) {
      const double v = ElementValue(plan, k, p, e);
      ApplyElement(m, ps.path, e, v);
      sum += v;
    }
    if (element_means) (*element_means)[p] = elements.empty() ? 0.0 : sum / static_cast<double>(elements.size());
  }
  if (elements_of) return m;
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

RunPlan PlanFromSweepFile(const std::string& sweep_path) {
  io::H5File f(sweep_path, io::H5File::Mode::kRead);
  const std::string text = f.ReadAttrString("/", "study_toml");
  const std::string spath = f.ReadAttrString("/", "study_path");
  const std::string base = f.ReadAttrString("/", "scenario_resolved_toml");
  std::vector<std::string> overrides;
  for (const std::string& o : f.ReadAttrStrings("/", "study_overrides")) overrides.push_back(o);
  io::StudySpec study = io::LoadStudyText(text, spath, overrides);
  RunPlan plan = MakePlan(study);
  plan.base_resolved = base;  // what the sweep ran, even if the files changed since
  return plan;
}

}  // namespace haulsim::sweep
