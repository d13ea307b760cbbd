// Study files (TOML) for `haulsim sweep`: a base scenario, the parameters to vary,
// the design, outputs, kept histories and limits. Documented in docs/study.md.
// This reader turns the file into plain data; src/sweep builds designs from it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace haulsim::io {

struct DistributionSpec {
  std::string kind = "uniform";  // uniform, normal, truncated_normal, lognormal, discrete
  double min = 0.0, max = 1.0, mean = 0.0, std = 1.0, mu = 0.0, sigma = 1.0;
  std::vector<double> values, weights;  // discrete
  int levels = 0;                       // grid levels (0: design default)
};

struct ParameterSpec {
  std::string path;                 // dotted scenario path, or "consist.layout"
  std::string name;                 // column name in /design (defaults to the path)
  std::string per = "all";          // "all", "connection" (each connection drawn), "vehicle"
  DistributionSpec dist;
  std::vector<std::string> layouts;  // categorical consist.layout values
  std::string units;                // for messages; the run plan takes the unit from the parameter table
  int line = 0;                     // of its [[parameter]] table in the study file
  // drawn jointly from a calibration (dist.kind "calibration"): its group in
  // StudySpec::calibrations and its index there; further paths set to the same value
  int calibration = -1, calibration_index = -1;
  std::vector<std::string> more_paths;
  bool categorical() const { return !layouts.empty(); }
};

struct LimitSpec {
  std::string output;
  double max = 0.0;        // in SI (converted from `unit`)
  std::string text;        // as written, e.g. "max_buff_force <= 2250 kN"
};

// A calibration the study draws from ([[calibration]]): the fitted values with a
// standard error, jointly normal with the fitted covariance, truncated to the fit's
// bounds. Values without a standard error (at a bound, not identifiable) are held at
// their fitted value.
struct CalibrationDraw {
  std::string file;                    // the FIT.h5 (resolved)
  int line = 0;
  std::vector<std::string> names;      // drawn parameters
  std::vector<double> mean, lower, upper;  // file units
  std::vector<double> covariance;      // drawn x drawn, row-major
};

struct StudySpec {
  std::string path, text;            // the study file and its text
  std::vector<std::string> overrides;  // --set applied to the study (stored, hashed, replayed)
  std::string scenario_path;         // base scenario (resolved path)
  std::vector<std::string> scenario_overrides;  // `set = [...]` applied to the base scenario
  std::string method = "monte_carlo";
  int samples = 16;
  int morris_levels = 4;
  int grid_levels = 3;
  std::uint64_t seed = 1;
  std::vector<ParameterSpec> parameters;  // [[parameter]] tables, then the drawn calibration values
  std::vector<CalibrationDraw> calibrations;
  std::vector<std::string> outputs;  // sweep outputs to store (io/outputs.h; default: all)
  std::vector<LimitSpec> limits;
  std::string on_failure = "continue";  // or "abort"
  // kept histories
  int keep_first = 0;
  int keep_worst = 0;
  bool keep_all = false;            // every done run, at history_interval_s
  std::string worst_by = "max_buff_force";
  double history_interval_s = 1.0;
  std::string resolved_toml;          // every value in force
};

// The SI factor of a limit unit ("kN" -> 1e3, "g" -> 9.80665, "" -> 1); false if unknown.
bool LimitUnitFactor(const std::string& unit, double* factor);

// Throws InputError naming the file, line, key and what is allowed.
StudySpec LoadStudy(const std::string& path, const std::vector<std::string>& overrides = {});
// The same from study text (as stored in a sweep file); `path` anchors relative paths.
StudySpec LoadStudyText(const std::string& text, const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace haulsim::io
