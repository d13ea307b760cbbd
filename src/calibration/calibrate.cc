#include "calibration/calibrate.h"

#include <ceres/ceres.h>
#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "io/input_error.h"
#include "sweep/design.h"

namespace haulsim::calibration {
namespace {

std::string Num(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

// Residuals of every fitting test for the fitted values in unit coordinates, with
// central-difference derivatives (one-sided at a bound).
class TripResiduals : public ceres::CostFunction {
 public:
  // `loss` (may be null): the robust loss applied to each scaled residual
  TripResiduals(const std::vector<FitParameter>& params, const std::vector<TestModel>& tests, double step,
                bool central, const ceres::LossFunction* loss)
      : params_(params), tests_(tests), step_(step), central_(central), loss_(loss) {
    int n = 0;
    for (const TestModel& t : tests) n += static_cast<int>(t.residual_count());
    set_num_residuals(n);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(params.size()));
  }

  // r = (prediction - measurement) / sigma for unit coordinates x
  bool Residuals(const double* x, double* r) const {
    std::vector<double> values(params_.size());
    for (std::size_t p = 0; p < params_.size(); ++p) values[p] = params_[p].ToValue(std::clamp(x[p], 0.0, 1.0));
    std::size_t at = 0;
    std::vector<double> pred;
    for (const TestModel& t : tests_) {
      TrainModel m = t.model();
      if (!ApplyValues(params_, values, m, nullptr)) return false;
      if (!t.Predict(m, pred)) return false;
      const std::size_t n = t.test().time_s.size();
      for (std::size_t u = 0; u < t.used().size(); ++u) {
        const io::MeasuredChannel& ch = t.test().channels[t.used()[u].channel];
        const double s = t.used()[u].sigma;
        for (std::size_t k = 0; k < n; ++k) r[at++] = (pred[u * n + k] - ch.values[k]) / s;
      }
    }
    return true;
  }

  // The robust loss acts on every residual, not on the block: with s = r^2 the
  // residual handed to Ceres is sign(r) sqrt(rho(s)), so the sum of squares Ceres
  // minimises is sum rho(r_k^2); its derivative is rho'(s) r / sqrt(rho(s)) dr/dx.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!loss_) return EvaluatePlain(parameters, residuals, jacobians);
    const std::size_t P = params_.size(), n = static_cast<std::size_t>(num_residuals());
    if (!EvaluatePlain(parameters, residuals, jacobians)) return false;
    for (std::size_t k = 0; k < n; ++k) {
      const double r = residuals[k], s = r * r;
      double rho[3];
      loss_->Evaluate(s, rho);
      const double rt = std::copysign(std::sqrt(std::max(rho[0], 0.0)), r);
      const double d = rt != 0.0 ? rho[1] * r / rt : std::sqrt(std::max(rho[1], 0.0));
      residuals[k] = rt;
      if (jacobians && jacobians[0])
        for (std::size_t p = 0; p < P; ++p) jacobians[0][k * P + p] *= d;
    }
    return true;
  }

  bool EvaluatePlain(double const* const* parameters, double* residuals, double** jacobians) const {
    const double* x = parameters[0];
    if (!Residuals(x, residuals)) return false;
    if (!jacobians || !jacobians[0]) return true;
    const std::size_t P = params_.size(), n = static_cast<std::size_t>(num_residuals());
    std::vector<double> xp(x, x + P), rp(n), rm(residuals, residuals + n);
    for (std::size_t p = 0; p < P; ++p) {
      const double h = step_;
      double up = x[p] + h, dn = central_ ? x[p] - h : x[p];
      if (up > 1.0) {  // at the upper bound: step down instead
        up = x[p];
        dn = x[p] - h;
      }
      if (dn < 0.0) dn = x[p];
      xp[p] = up;
      if (!Residuals(xp.data(), rp.data())) return false;
      if (dn != x[p]) {
        xp[p] = dn;
        if (!Residuals(xp.data(), rm.data())) return false;
      } else {
        std::copy(residuals, residuals + n, rm.begin());
      }
      xp[p] = x[p];
      const double d = up - dn;
      for (std::size_t k = 0; k < n; ++k) jacobians[0][k * P + p] = (rp[k] - rm[k]) / d;
    }
    return true;
  }

 private:
  const std::vector<FitParameter>& params_;
  const std::vector<TestModel>& tests_;
  double step_;
  bool central_;
  const ceres::LossFunction* loss_;
};

ceres::LossFunction* MakeLoss(const std::string& name, double scale) {
  if (name == "huber") return new ceres::HuberLoss(scale);
  if (name == "soft_l1") return new ceres::SoftLOneLoss(scale);
  if (name == "cauchy") return new ceres::CauchyLoss(scale);
  return nullptr;  // trivial: plain least squares
}

ceres::Solver::Options SolverOptions(const io::CalibrationSpec& spec) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = spec.max_iterations;
  o.num_threads = 1;  // the starts run in parallel
  o.function_tolerance = 1e-10;
  o.parameter_tolerance = 1e-10;
  o.gradient_tolerance = 1e-12;
  o.logging_type = ceres::SILENT;
  return o;
}

// Scrambled-by-shift Sobol points in [0.02, 0.98]^P for the starts after the first.
std::vector<double> StartPoint(int i, std::size_t P, std::uint64_t seed) {
  std::vector<double> x(P);
  for (std::size_t d = 0; d < P; ++d) {
    std::uint64_t h = seed * 0x9E3779B97F4A7C15ULL + (d + 1) * 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 31;
    const double shift = static_cast<double>(h >> 11) * 0x1.0p-53;
    const double u = d < static_cast<std::size_t>(sweep::kSobolMaxDimensions)
                         ? sweep::SobolPoint(static_cast<std::uint64_t>(i), static_cast<int>(d))
                         : 0.5;
    const double v = u + shift;
    x[d] = 0.02 + 0.96 * (v - std::floor(v));
  }
  return x;
}

}  // namespace

std::vector<FitParameter> ResolveFitParameters(const io::CalibrationSpec& spec, const TrainModel& base) {
  std::vector<FitParameter> out;
  for (std::size_t k = 0; k < spec.parameters.size(); ++k) {
    const io::FitParameterSpec& ps = spec.parameters[k];
    const std::string where = spec.path + ":" + std::to_string(ps.line) + ": parameter[" + std::to_string(k + 1) + "]" +
                              (ps.name != ps.paths[0] ? " (" + ps.name + ")" : "");
    FitParameter p;
    p.name = ps.name;
    p.paths = ps.paths;
    p.line = ps.line;
    for (const std::string& path : ps.paths) {
      try {
        p.refs.push_back(io::ResolveParameter(base, path));
      } catch (const io::InputError& e) {
        throw io::InputError(where + ": " + e.what());
      }
    }
    const io::Binding& b = *p.refs[0].binding;
    for (const io::ParameterRef& r : p.refs)
      if (r.binding->unit != b.unit)
        throw io::InputError(where + ": its paths have different units (" + b.unit + " and " + r.binding->unit +
                             "); one parameter sets values of one unit");
    if (b.integer) throw io::InputError(where + ": " + b.Pattern() + " takes whole numbers and cannot be fitted");
    p.unit = b.unit;
    p.start = ps.start;
    // bounds: as given, else the table's range (an open end moved inside by 1e-9 of it)
    const double span = b.hi - b.lo;
    p.min = std::isfinite(ps.min) ? ps.min : b.lo + (b.lo_open ? 1e-9 * span : 0.0);
    p.max = std::isfinite(ps.max) ? ps.max : b.hi - (b.hi_open ? 1e-9 * span : 0.0);
    if (!(p.min < p.max))
      throw io::InputError(where + ": bounds min = " + Num(p.min) + " and max = " + Num(p.max) + " need min < max");
    for (double v : {p.min, p.max})
      if (!b.InRange(v))
        throw io::InputError(where + ": the bound " + Num(v) + " is not allowed: " + ps.paths[0] + " must be in " +
                             b.RangeText());
    if (!(p.start >= p.min && p.start <= p.max))
      throw io::InputError(where + ": start = " + Num(p.start) + " is outside its bounds [" + Num(p.min) + ", " +
                           Num(p.max) + "] " + p.unit);
    out.push_back(std::move(p));
  }
  return out;
}

bool ApplyValues(const std::vector<FitParameter>& params, const std::vector<double>& values, TrainModel& m,
                 std::string* why) {
  try {
    for (std::size_t p = 0; p < params.size(); ++p)
      for (const io::ParameterRef& r : params[p].refs) io::SetParameter(m, r, values[p]);
    io::FinishParameters(m);
    if (const auto bad = io::CheckRules(m, true); !bad.empty()) {
      if (why) *why = bad[0].path + " " + bad[0].message;
      return false;
    }
    Validate(m);
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return false;
  }
  return true;
}

FitResult Calibrate(const io::CalibrationSpec& spec, const std::vector<FitParameter>& params,
                    const std::vector<TestModel>& fit, const std::vector<TestModel>& held_out) {
  const auto t0 = std::chrono::steady_clock::now();
  FitResult R;
  R.params = params;
  const std::size_t P = params.size();
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(spec.loss, spec.loss_scale));
  const TripResiduals residuals(params, fit, spec.diff_step, spec.derivatives == "central", loss.get());
  R.residuals = static_cast<std::size_t>(residuals.num_residuals());
  const ceres::Solver::Options options = SolverOptions(spec);

  // multi-start: the given start, then Sobol points
  const int S = spec.starts;
  R.starts.resize(static_cast<std::size_t>(S));
  std::vector<std::string> reports(static_cast<std::size_t>(S));
  const int threads = spec.threads > 0 ? spec.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int s = 0; s < S; ++s) {
    std::vector<double> x(P);
    if (s == 0) {
      for (std::size_t p = 0; p < P; ++p) x[p] = params[p].ToUnit(params[p].start);
    } else {
      x = StartPoint(s, P, spec.seed);
    }
    StartResult& sr = R.starts[static_cast<std::size_t>(s)];
    for (std::size_t p = 0; p < P; ++p) sr.start.push_back(params[p].ToValue(x[p]));
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddResidualBlock(const_cast<TripResiduals*>(&residuals), nullptr, x.data());
    for (std::size_t p = 0; p < P; ++p) {
      problem.SetParameterLowerBound(x.data(), static_cast<int>(p), 0.0);
      problem.SetParameterUpperBound(x.data(), static_cast<int>(p), 1.0);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    sr.cost = summary.final_cost;
    sr.iterations = static_cast<int>(summary.iterations.size());
    sr.usable = summary.IsSolutionUsable();
    sr.termination = ceres::TerminationTypeToString(summary.termination_type);
    for (std::size_t p = 0; p < P; ++p) sr.value.push_back(params[p].ToValue(x[p]));
    reports[static_cast<std::size_t>(s)] = summary.FullReport();
  }
  for (int s = 0; s < S; ++s)
    if (R.starts[s].usable && (R.best < 0 || R.starts[s].cost < R.starts[R.best].cost)) R.best = s;
  if (R.best < 0) throw std::runtime_error("no start gave a usable solution: " + reports[0]);
  R.summary = reports[static_cast<std::size_t>(R.best)];
  R.value = R.starts[R.best].value;
  {
    std::ostringstream os;
    os << "Levenberg-Marquardt, dense QR, " << spec.max_iterations << " iterations at most, function tolerance "
       << options.function_tolerance << ", parameter tolerance " << options.parameter_tolerance
       << "; loss " << spec.loss << " (scale " << spec.loss_scale << " sigma); " << spec.derivatives
       << " differences, step " << spec.diff_step << " of each range; integration "
       << (spec.integration == "fixed" ? "fixed step " + Num(spec.time_step_s) + " s" : std::string("adaptive")) << "; " << S
       << " starts on " << threads << " thread(s), Ceres single-threaded in each";
    R.options = os.str();
  }

  // uncertainty at the best values: parameters at a bound are held constant
  std::vector<double> x(P);
  for (std::size_t p = 0; p < P; ++p) x[p] = params[p].ToUnit(R.value[p]);
  R.at_bound.assign(P, 0);
  std::vector<int> constant;
  for (std::size_t p = 0; p < P; ++p) {
    if (x[p] <= 1e-6) R.at_bound[p] = -1;
    if (x[p] >= 1.0 - 1e-6) R.at_bound[p] = 1;
    if (R.at_bound[p] != 0) {
      constant.push_back(static_cast<int>(p));
      R.notes.push_back(params[p].name + " is at its " + (R.at_bound[p] < 0 ? "lower" : "upper") + " bound (" +
                        Num(R.at_bound[p] < 0 ? params[p].min : params[p].max) + " " + params[p].unit +
                        "): no standard error; widen the bound if the value is plausible beyond it");
    }
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddResidualBlock(const_cast<TripResiduals*>(&residuals), nullptr, x.data());
  if (!constant.empty() && constant.size() < P)
    problem.SetManifold(x.data(), new ceres::SubsetManifold(static_cast<int>(P), constant));
  // chi-square and the Jacobian (unit coordinates, every parameter) at the best values
  ceres::CRSMatrix J;
  {
    std::vector<double> xa = x;
    ceres::Problem plain_problem(po);
    plain_problem.AddResidualBlock(const_cast<TripResiduals*>(&residuals), nullptr, xa.data());
    plain_problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &J);
  }
  std::vector<double> plain(R.residuals);
  residuals.Residuals(x.data(), plain.data());
  for (double v : plain) R.chi2 += v * v;
  const std::size_t free = P - constant.size();
  R.chi2_reduced = R.residuals > free ? R.chi2 / static_cast<double>(R.residuals - free) : NAN;
  Eigen::MatrixXd Jd = Eigen::MatrixXd::Zero(J.num_rows, J.num_cols);
  for (int row = 0; row < J.num_rows; ++row)
    for (int k = J.rows[row]; k < J.rows[row + 1]; ++k) Jd(row, J.cols[k]) = J.values[k];
  std::vector<int> free_idx;
  for (std::size_t p = 0; p < P; ++p)
    if (R.at_bound[p] == 0) free_idx.push_back(static_cast<int>(p));
  R.identifiable.assign(P, 1);
  R.std_error.assign(P, NAN);
  R.covariance.assign(P * P, NAN);
  R.correlation.assign(P * P, NAN);
  if (!free_idx.empty()) {
    Eigen::MatrixXd Jf(Jd.rows(), static_cast<Eigen::Index>(free_idx.size()));
    for (std::size_t j = 0; j < free_idx.size(); ++j) Jf.col(static_cast<Eigen::Index>(j)) = Jd.col(free_idx[j]);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jf, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    for (Eigen::Index i = 0; i < sv.size(); ++i) R.singular_values.push_back(sv(i));
    const double smax = sv.size() ? sv(0) : 0.0;
    for (Eigen::Index i = 0; i < sv.size(); ++i) {
      if (smax > 0.0 && sv(i) > 1e-6 * smax) continue;
      // a direction the data do not see: name the parameters that make it up
      const Eigen::VectorXd v = svd.matrixV().col(i);
      std::string names;
      for (Eigen::Index j = 0; j < v.size(); ++j) {
        if (std::abs(v(j)) < 0.2) continue;
        const std::size_t p = static_cast<std::size_t>(free_idx[static_cast<std::size_t>(j)]);
        R.identifiable[p] = 0;
        names += (names.empty() ? "" : ", ") + params[p].name;
      }
      R.notes.push_back("not identifiable from these tests: " + names + " (Jacobian singular value " +
                        Num(smax > 0 ? sv(i) / smax : 0.0, 3) + " of the largest; the data fix at most a combination of them)");
    }
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.min_reciprocal_condition_number = 1e-12;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks{{x.data(), x.data()}};
    std::vector<double> cx(P * P, 0.0);
    if (cov.Compute(blocks, &problem) && cov.GetCovarianceBlock(x.data(), x.data(), cx.data())) {
      const double scale = std::isfinite(R.chi2_reduced) ? std::max(1.0, R.chi2_reduced) : 1.0;
      for (std::size_t i = 0; i < P; ++i)
        for (std::size_t j = 0; j < P; ++j) {
          if (R.at_bound[i] != 0 || R.at_bound[j] != 0) continue;
          const double di = params[i].max - params[i].min, dj = params[j].max - params[j].min;
          R.covariance[i * P + j] = scale * cx[i * P + j] * di * dj;
        }
      for (std::size_t i = 0; i < P; ++i) {
        const double vi = R.covariance[i * P + i];
        if (R.identifiable[i] && vi > 0.0) R.std_error[i] = std::sqrt(vi);
      }
      for (std::size_t i = 0; i < P; ++i)
        for (std::size_t j = 0; j < P; ++j) {
          const double vi = R.covariance[i * P + i], vj = R.covariance[j * P + j];
          if (vi > 0.0 && vj > 0.0) R.correlation[i * P + j] = R.covariance[i * P + j] / std::sqrt(vi * vj);
        }
      for (std::size_t i = 0; i < P; ++i)
        for (std::size_t j = i + 1; j < P; ++j) {
          const double c = R.correlation[i * P + j];
          if (std::isfinite(c) && std::abs(c) > 0.99)
            R.notes.push_back(params[i].name + " and " + params[j].name + " are correlated at " + Num(c, 4) +
                              ": the tests pin down mainly their combination, not each one");
        }
    } else {
      R.notes.push_back("the covariance could not be computed (the Jacobian is too close to singular)");
    }
    for (std::size_t p = 0; p < P; ++p)
      if (!R.identifiable[p]) R.std_error[p] = NAN;
  }

  // fit and hold-out errors, per test and channel
  auto metrics = [&](const TestModel& t, bool held) {
    TrainModel m = t.model();
    std::vector<double> pred;
    std::string why;
    if (!ApplyValues(params, R.value, m, &why) || !t.Predict(m, pred, &why))
      throw std::runtime_error("test " + t.test().id + " does not simulate with the fitted values: " + why);
    const std::size_t n = t.test().time_s.size();
    for (std::size_t u = 0; u < t.used().size(); ++u) {
      const io::MeasuredChannel& ch = t.test().channels[t.used()[u].channel];
      ChannelMetrics cm;
      cm.test = t.test().id;
      cm.channel = ch.name;
      cm.held_out = held;
      cm.unit = io::SiUnit(ch.quantity);
      double se = 0.0, lo = INFINITY, hi = -INFINITY, pm = 0.0, pf = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        const double d = pred[u * n + k] - ch.values[k];
        se += d * d;
        lo = std::min(lo, ch.values[k]);
        hi = std::max(hi, ch.values[k]);
        if (std::abs(ch.values[k]) > std::abs(pm)) pm = ch.values[k];
        if (std::abs(pred[u * n + k]) > std::abs(pf)) pf = pred[u * n + k];
      }
      cm.rmse = std::sqrt(se / static_cast<double>(n));
      cm.nrmse = hi > lo ? cm.rmse / (hi - lo) : NAN;
      cm.peak_measured = pm;
      cm.peak_fitted = pf;
      cm.peak_error = pm != 0.0 ? (std::abs(pf) - std::abs(pm)) / std::abs(pm) : NAN;
      R.metrics.push_back(cm);
    }
    R.predictions.push_back(std::move(pred));
  };
  for (const TestModel& t : fit) metrics(t, false);
  for (const TestModel& t : held_out) metrics(t, true);
  R.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

std::string FormatReport(const io::CalibrationSpec& spec, const FitResult& r) {
  std::ostringstream os;
  const std::size_t P = r.params.size();
  os << "calibrate: " << (spec.title.empty() ? spec.path : spec.title) << "\n";
  os << "  " << r.residuals << " residuals, chi2 " << Num(r.chi2) << ", reduced chi2 " << Num(r.chi2_reduced, 4)
     << (r.chi2_reduced > 1.0 ? " (standard errors scaled by sqrt of it)" : "") << "; best of " << r.starts.size()
     << " starts: start " << r.best << " (" << r.starts[r.best].termination << ", " << r.starts[r.best].iterations
     << " iterations); " << Num(r.wall_s, 3) << " s\n\n";
  std::size_t w = 9;
  for (const FitParameter& p : r.params) w = std::max(w, p.name.size());
  os << "  " << std::left << std::setw(static_cast<int>(w)) << "parameter" << "  " << std::setw(12) << "value"
     << std::setw(12) << "std error" << std::setw(26) << "95 % interval" << std::setw(13) << "unit" << "bounds\n";
  for (std::size_t p = 0; p < P; ++p) {
    const FitParameter& fp = r.params[p];
    os << "  " << std::setw(static_cast<int>(w)) << fp.name << "  " << std::setw(12) << Num(r.value[p]);
    if (r.at_bound[p] != 0) {
      os << std::setw(38) << (r.at_bound[p] < 0 ? "at lower bound" : "at upper bound");
    } else if (!r.identifiable[p]) {
      os << std::setw(38) << "not identifiable";
    } else if (std::isfinite(r.std_error[p])) {
      const double lo = r.value[p] - 1.96 * r.std_error[p], hi = r.value[p] + 1.96 * r.std_error[p];
      os << std::setw(12) << Num(r.std_error[p], 3) << std::setw(26) << ("[" + Num(lo) + ", " + Num(hi) + "]");
    } else {
      os << std::setw(38) << "(no covariance)";
    }
    os << std::setw(13) << (fp.unit.empty() ? "1" : fp.unit) << "[" << Num(fp.min) << ", " << Num(fp.max) << "]\n";
  }
  os << "\n  correlation:\n";
  for (std::size_t i = 0; i < P; ++i) {
    os << "  " << std::setw(static_cast<int>(w)) << r.params[i].name;
    for (std::size_t j = 0; j < P; ++j) {
      const double c = r.correlation[i * P + j];
      os << " " << std::right << std::setw(8) << (std::isfinite(c) ? Num(c, 3) : "-") << std::left;
    }
    os << "\n";
  }
  if (!r.notes.empty()) {
    os << "\n  notes:\n";
    for (const std::string& n : r.notes) os << "  - " << n << "\n";
  }
  os << "\n  errors per test and channel (peak: largest magnitude):\n";
  os << "  " << std::setw(22) << "test" << std::setw(12) << "channel" << std::setw(10) << "role" << std::setw(14)
     << "RMSE" << std::setw(10) << "NRMSE" << std::setw(14) << "peak meas." << std::setw(14) << "peak fitted"
     << "peak error\n";
  for (const ChannelMetrics& m : r.metrics) {
    const double k = m.unit == "N" ? 1e-3 : m.unit == "m" ? 1e3 : m.unit == "Pa" ? 1e-3 : 1.0;
    const std::string u = m.unit == "N" ? " kN" : m.unit == "m" ? " mm" : m.unit == "Pa" ? " kPa" : " m/s";
    os << "  " << std::setw(22) << m.test << std::setw(12) << m.channel << std::setw(10) << (m.held_out ? "held out" : "fit")
       << std::setw(14) << (Num(m.rmse * k, 4) + u) << std::setw(10) << (Num(100 * m.nrmse, 3) + " % ") << std::setw(14)
       << (Num(m.peak_measured * k, 5) + u) << std::setw(14) << (Num(m.peak_fitted * k, 5) + u)
       << Num(100 * m.peak_error, 3) << " %\n";
  }
  // the spread of the best starts
  std::vector<int> order(r.starts.size());
  for (std::size_t s = 0; s < order.size(); ++s) order[s] = static_cast<int>(s);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const bool ua = r.starts[a].usable, ub = r.starts[b].usable;
    return ua != ub ? ua : r.starts[a].cost < r.starts[b].cost;
  });
  const double best = r.starts[r.best].cost;
  int near = 0;
  for (const StartResult& s : r.starts) near += s.usable && s.cost <= best * 1.01 + 1e-12;
  os << "\n  starts (best first; " << near << " of " << r.starts.size() << " end within 1 % of the best cost):\n";
  for (std::size_t k = 0; k < order.size() && k < 8; ++k) {
    const StartResult& s = r.starts[order[k]];
    os << "  start " << std::setw(3) << order[k] << " cost " << std::setw(12) << Num(s.cost) << " ";
    for (std::size_t p = 0; p < P; ++p) os << " " << Num(s.value[p], 5);
    os << "  (" << s.termination << ", " << s.iterations << " it.)\n";
  }
  return os.str();
}

}  // namespace haulsim::calibration
