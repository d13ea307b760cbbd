// Derivative choices for calibration, measured side by side: central or forward
// differences, on fixed-step or adaptive simulations of the impact. The data are two
// noise-free impacts (5 and 7 km/h) made by haulsim's own model with known buff-side
// values; each variant starts from the library values. Prints iterations, residual
// evaluations, the largest relative error against the truth, and wall time.
// Usage: calibration_derivatives [REPEATS]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "calibration/calibrate.h"
#include "io/scenario.h"

using namespace haulsim;

namespace {
io::MeasuredTest Impact(double kmh, const TrainModel& truth) {
  io::MeasuredTest t;
  t.id = "impact_" + std::to_string(static_cast<int>(kmh));
  t.meta_path = "(synthetic)";
  t.type = io::TestType::kImpact;
  t.sample_rate_Hz = 2000.0;
  for (int k = 0; k < 2400; ++k) t.time_s.push_back(k / 2000.0);
  t.masses_kg = {93e3, 93e3};
  t.impact_speed_mps = kmh / 3.6;
  io::MeasuredChannel f, d;
  f.name = "force"; f.quantity = io::Quantity::kCouplerForce; f.noise = 5e3;
  d.name = "deflection"; d.quantity = io::Quantity::kDeflection; d.noise = 2e-4;
  f.values.assign(t.time_s.size(), 0.0);
  d.values = f.values;
  t.channels = {f, d};
  const calibration::TestModel tm(truth, t, "histories", 2e-5);  // finer than the fits
  std::vector<double> pred;
  tm.Predict(tm.model(), pred);
  const std::size_t n = t.time_s.size();
  for (std::size_t u = 0; u < 2; ++u)
    for (std::size_t k = 0; k < n; ++k) t.channels[u].values[k] = pred[u * n + k];
  return t;
}
}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  const TrainModel base = io::LoadScenario(HAULSIM_SOURCE_DIR "/studies/impact/impact_5kmh.toml").model;
  io::CalibrationSpec spec;
  spec.path = "(bench)";
  spec.loss = "trivial";
  spec.starts = 1;
  spec.threads = 1;
  spec.max_iterations = 60;
  auto add = [&](const char* path, double start, double lo, double hi) {
    io::FitParameterSpec p;
    p.name = path;
    p.paths = {path};
    p.start = start;
    p.min = lo;
    p.max = hi;
    spec.parameters.push_back(p);
  };
  add("draft_gears.MT2.buff.preload_kN", 200, 100, 400);
  add("draft_gears.MT2.buff.spring_force_full_kN", 934, 600, 1500);
  add("draft_gears.MT2.buff.wedge_angle_deg", 30, 26, 36);
  add("draft_gears.MT2.slack_mm", 9.8, 4, 20);
  const auto params = calibration::ResolveFitParameters(spec, base);
  const std::vector<double> truth = {250.0, 1100.0, 32.0, 12.0};
  TrainModel tm = base;
  calibration::ApplyValues(params, truth, tm, nullptr);
  const io::MeasuredTest t5 = Impact(5, tm), t7 = Impact(7, tm);
  std::printf("%-9s %-9s %6s %12s %14s %10s\n", "diff", "steps", "iter", "final cost", "max rel error", "wall s");
  for (const char* integ : {"fixed", "adaptive"}) {
    for (const char* diff : {"central", "forward"}) {
      for (int rep = 0; rep < repeats; ++rep) {
        io::CalibrationSpec s = spec;
        s.derivatives = diff;
        s.integration = integ;
        const double step = std::string(integ) == "fixed" ? 1e-4 : 0.0;
        std::vector<calibration::TestModel> fit;
        fit.emplace_back(base, t5, "histories", step);
        fit.emplace_back(base, t7, "histories", step);
        const auto t0 = std::chrono::steady_clock::now();
        const calibration::FitResult r = calibration::Calibrate(s, params, fit, {});
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        double err = 0.0;
        for (std::size_t p = 0; p < truth.size(); ++p) err = std::max(err, std::abs(r.value[p] - truth[p]) / truth[p]);
        std::printf("%-9s %-9s %6d %12.4g %14.3g %10.2f\n", diff, integ, r.starts[0].iterations, r.starts[0].cost, err,
                    wall);
      }
    }
  }
  return 0;
}
