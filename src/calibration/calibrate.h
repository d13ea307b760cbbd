// `haulsim calibrate`: fits model parameters to measured tests with Ceres.
//
// The problem (docs/calibration.md): minimise sum_k rho(r_k^2) over the fitted values,
// r_k = (prediction - measurement) / sigma_channel at every measured sample of every
// fitting test, within bounds. Parameters come from the parameter table (path, unit,
// default range as bounds) and are fitted in unit coordinates x = (p - min) / (max -
// min). The model is not smooth everywhere (slack, friction switching, solid gears),
// so derivatives are central differences of the simulated trip, with a fixed
// integration step so that the simulated histories depend continuously on the
// values. Multi-start: the given start, then Sobol points, each solved
// single-threaded, in parallel over starts. Uncertainty: ceres::Covariance at the
// best start (parameters at a bound held constant through a SubsetManifold), scaled
// by the reduced chi-square when that exceeds 1; identifiability from the singular
// values of the Jacobian (Eigen) and the correlations.
#pragma once

#include <string>
#include <vector>

#include "calibration/test_model.h"
#include "engine/train_model.h"
#include "io/calibration_spec.h"
#include "io/measured.h"
#include "io/parameters.h"

namespace haulsim::calibration {

struct FitParameter {
  std::string name, unit;
  std::vector<std::string> paths;
  std::vector<io::ParameterRef> refs;
  double start = 0.0, min = 0.0, max = 0.0;  // file units
  int line = 0;
  double ToValue(double x) const { return min + x * (max - min); }
  double ToUnit(double v) const { return (v - min) / (max - min); }
};

struct StartResult {
  std::vector<double> start, value;  // file units
  double cost = 0.0;                 // Ceres cost (with the robust loss)
  int iterations = 0;
  bool usable = false;
  std::string termination;
};

struct ChannelMetrics {
  std::string test, channel, unit;   // unit: SI
  bool held_out = false;
  double rmse = 0.0, nrmse = 0.0;    // SI; RMSE / range of the measured channel
  double peak_measured = 0.0, peak_fitted = 0.0, peak_error = 0.0;  // peak |value|; relative error
};

struct FitResult {
  std::vector<FitParameter> params;
  std::vector<double> value, std_error;     // file units; std_error NaN where not reported
  std::vector<int> at_bound;                // -1 at min, +1 at max, 0 inside
  std::vector<int> identifiable;            // 1 yes, 0 no (see notes)
  std::vector<double> covariance, correlation;  // P x P row-major (file units); NaN where undefined
  std::vector<std::string> notes;           // identifiability and bound findings, in words
  std::vector<double> singular_values;      // of the Jacobian in unit coordinates
  double chi2 = 0.0, chi2_reduced = 0.0;    // sum r^2 at the best values, / (n - p)
  std::size_t residuals = 0;
  std::vector<StartResult> starts;          // in start order
  int best = -1;
  std::vector<ChannelMetrics> metrics;      // fitting tests, then held-out tests
  std::vector<std::vector<double>> predictions;  // per test (fit, then held out): channel-major
  std::string summary;                      // Ceres FullReport of the best start
  std::string options;                      // the solver options in force, as text
  double wall_s = 0.0;
};

// Resolves the calibration's parameters against the base model and checks bounds
// and start values (InputError naming the calibration file, line and parameter).
std::vector<FitParameter> ResolveFitParameters(const io::CalibrationSpec& spec, const TrainModel& base);

// Sets fitted values (file units) on a test's model; false with a reason if a rule
// or Validate refuses them.
bool ApplyValues(const std::vector<FitParameter>& params, const std::vector<double>& values, TrainModel& m,
                 std::string* why);

FitResult Calibrate(const io::CalibrationSpec& spec, const std::vector<FitParameter>& params,
                    const std::vector<TestModel>& fit, const std::vector<TestModel>& held_out);

// The printed report.
std::string FormatReport(const io::CalibrationSpec& spec, const FitResult& r);

}  // namespace haulsim::calibration
