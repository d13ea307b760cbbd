// Outputs of `haulsim calibrate` (layout in docs/calibration.md):
//  - FIT.h5: the measured data, fitted curves and residuals of every test, the fitted
//    values, standard errors, covariance and correlation, every start, the options
//    and the full solver summary; a `units` attribute on every dataset;
//  - FIT.params.toml: the fitted values as scenario keys, for a scenario or study to
//    include directly.
#pragma once

#include <string>
#include <vector>

#include "calibration/calibrate.h"

namespace haulsim::calibration {

// Writes OUT.h5 (through OUT.h5.partial, renamed when complete). Throws on failure.
void WriteFitFile(const std::string& path, const io::CalibrationSpec& spec, const FitResult& r,
                  const std::vector<const TestModel*>& tests);
// The parameter file's name for OUT.h5: OUT.params.toml.
std::string ParamsFileName(const std::string& fit_path);
// Writes the fitted values as TOML tables (each path set), with the standard errors
// in comments. Written through a temporary file and renamed.
void WriteParamsToml(const std::string& path, const io::CalibrationSpec& spec, const FitResult& r);

}  // namespace haulsim::calibration
