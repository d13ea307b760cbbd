#include "app/calibrate_command.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "calibration/calibrate.h"
#include "calibration/fit_file.h"
#include "io/calibration_spec.h"
#include "io/input_error.h"
#include "io/measured.h"
#include "io/scenario.h"

namespace haulsim::app {

int CalibrateCommand(const CalibrateArgs& a) {
  io::CalibrationSpec spec;
  io::Scenario base;
  std::vector<io::MeasuredTest> campaign;
  std::vector<calibration::TestModel> fit, held;
  std::vector<calibration::FitParameter> params;
  if (a.threads < 0 || a.threads > 1024) {
    std::cerr << "error: --threads " << a.threads << ": allowed are 1 to 1024 threads, or 0 for the file's setting\n";
    return 2;
  }
  try {
    spec = io::LoadCalibration(a.calibration);
    if (a.threads > 0) spec.threads = a.threads;
    base = io::LoadScenario(spec.scenario, io::ScenarioOptions{spec.fixed});
    campaign = io::ReadCampaign(spec.campaign);
    const io::TestType want = spec.model == "draft_gear" ? io::TestType::kImpact : io::TestType::kBrakeRig;
    auto pick = [&](const std::string& id) -> const io::MeasuredTest& {
      std::string known;
      for (const io::MeasuredTest& t : campaign) {
        if (t.id == id) {
          if (t.type != want)
            throw io::InputError(spec.path + ": test \"" + id + "\" (" + t.meta_path + ") is a " +
                                 (t.type == io::TestType::kImpact ? "impact" : "brake_rig") + " test; model = \"" +
                                 spec.model + "\" fits " + (want == io::TestType::kImpact ? "impact" : "brake_rig") +
                                 " tests");
          return t;
        }
        known += (known.empty() ? "" : ", ") + t.id;
      }
      throw io::InputError(spec.path + ": the campaign " + spec.campaign + " has no test \"" + id + "\" (it has: " +
                           (known.empty() ? "none" : known) + ")");
    };
    for (const std::string& id : spec.fit) fit.emplace_back(base.model, pick(id), spec.residual, spec.integration == "fixed" ? spec.time_step_s : 0.0);
    for (const std::string& id : spec.validate) held.emplace_back(base.model, pick(id), spec.residual, spec.integration == "fixed" ? spec.time_step_s : 0.0);
    params = calibration::ResolveFitParameters(spec, base.model);
    for (const calibration::FitParameter& p : params) {
      const bool gear = p.paths[0].rfind("draft_gears.", 0) == 0;
      const bool brake = p.paths[0].rfind("air_brake.", 0) == 0;
      if ((spec.model == "draft_gear" && !gear) || (spec.model == "air_brake" && !brake))
        throw io::InputError(spec.path + ":" + std::to_string(p.line) + ": parameter " + p.name + ": model = \"" +
                             spec.model + "\" fits " + (spec.model == "draft_gear" ? "draft_gears.*" : "air_brake.*") +
                             " values");
    }
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (!a.quiet)
    std::cerr << "calibrate: " << params.size() << " parameter(s), " << fit.size() << " fitting and " << held.size()
              << " held-out test(s), " << spec.starts << " start(s)\n";
  calibration::FitResult r;
  try {
    r = calibration::Calibrate(spec, params, fit, held);
  } catch (const std::exception& e) {
    std::cerr << "error: the fit failed: " << e.what() << "\n";
    return 3;
  }
  std::cout << calibration::FormatReport(spec, r);
  if (!a.quiet) std::cout << "\n  solver summary of the best start:\n" << r.summary << "\n";
  std::vector<const calibration::TestModel*> all;
  for (const auto& t : fit) all.push_back(&t);
  for (const auto& t : held) all.push_back(&t);
  const std::string params_file = calibration::ParamsFileName(a.output);
  try {
    calibration::WriteFitFile(a.output, spec, r, all);
    calibration::WriteParamsToml(params_file, spec, r);
  } catch (const std::exception& e) {
    std::cerr << "error: writing " << a.output << ": " << e.what() << "\n";
    return 4;
  }
  std::cout << "\ncalibrate: wrote " << a.output << " and " << params_file << "\n";
  return 0;
}

}  // namespace haulsim::app
