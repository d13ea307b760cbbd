// `haulsim calibrate CALIB.toml -o FIT.h5`: fits the draft gear to impact tests or the
// air brake to rig tests (docs/calibration.md).
#pragma once

#include <string>

namespace haulsim::app {

struct CalibrateArgs {
  std::string calibration;
  std::string output;
  int threads = 0;
  bool quiet = false;
};

// Exit code: 0 ok, 2 bad input (calibration file, measured data, parameters), 3 the fit
// failed (no start gave a usable solution), 4 output error.
int CalibrateCommand(const CalibrateArgs& args);

}  // namespace haulsim::app
