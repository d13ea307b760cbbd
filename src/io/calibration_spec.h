// Calibration files (TOML) for `haulsim calibrate`: the campaign, the model and base
// scenario, the parameters to fit (start, bounds), values held fixed, the tests for
// fitting and for hold-out validation, the residual and the solver options.
// Documented in docs/calibration.md. Errors name file, line, key, value and range.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace haulsim::io {

struct FitParameterSpec {
  std::string name;                 // shown in reports (default: the first path)
  std::vector<std::string> paths;   // parameter-table paths all set to this value
  double start = 0.0, min = 0.0, max = 0.0;  // file units
  int line = 0;
};

struct CalibrationSpec {
  std::string path, text;
  std::string title;
  std::string model;                // "draft_gear" or "air_brake"
  std::string campaign;             // folder (resolved)
  std::string scenario;             // base scenario (resolved)
  std::vector<std::string> fixed;   // "path=value" set on the base scenario (held fixed)
  std::vector<std::string> fit;     // test ids used for fitting
  std::vector<std::string> validate;  // test ids held out
  std::vector<FitParameterSpec> parameters;
  // residual: "histories" (every measured channel against time), "force" (impact: the
  // coupler force only), or "force_deflection" (impact: the gear law of Eq. (1)
  // evaluated at the measured deflection and its rate, against the measured force; no
  // simulation, so timing errors do not count)
  std::string residual = "histories";
  std::string loss = "huber";       // trivial, huber, soft_l1, cauchy
  double loss_scale = 3.0;          // in noise standard deviations
  int starts = 8;                   // multi-start: the start values, then Sobol points
  std::uint64_t seed = 1;
  int max_iterations = 60;
  double diff_step = 1e-4;          // finite-difference step, as a fraction of each range
  std::string derivatives = "central";  // "central" or "forward" differences
  std::string integration = "fixed";    // impacts: "fixed" step (time_step_s) or "adaptive"
  double time_step_s = 1e-4;        // fixed integration step of the impact simulations
  int threads = 0;                  // 0: all cores (starts run in parallel)
  std::string resolved_toml;        // every value in force
};

CalibrationSpec LoadCalibration(const std::string& path);

}  // namespace haulsim::io
