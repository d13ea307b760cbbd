// Per-run model build cost of a sweep against the cost of the run itself.
//
// Loads a study (default bench/studies/impact_build.toml: two-wagon impacts with a
// whole-train, a per-connection and a per-vehicle parameter), then times, side by
// side in one process, BuildRunModel for every run and RunTrip of the built model.
// Prints medians and their ratio. Usage: build_cost [STUDY.toml] [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/simulation.h"
#include "io/study.h"
#include "sweep/sweep.h"

namespace {
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

int main(int argc, char** argv) {
  using clock = std::chrono::steady_clock;
  const std::string study = argc > 1 ? argv[1] : HAULSIM_SOURCE_DIR "/bench/studies/impact_build.toml";
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const auto tp0 = clock::now();
  const haulsim::sweep::RunPlan plan = haulsim::sweep::MakePlan(haulsim::io::LoadStudy(study));
  const double plan_s = std::chrono::duration<double>(clock::now() - tp0).count();
  std::vector<double> build_us, run_us;
  double sink = 0.0;
  for (int rep = 0; rep < repeats; ++rep) {
    for (std::size_t k = 0; k < plan.rows; ++k) {
      const auto t0 = clock::now();
      const haulsim::TrainModel m = haulsim::sweep::BuildRunModel(plan, k);
      const auto t1 = clock::now();
      const haulsim::TripResult r = haulsim::RunTrip(m);
      const auto t2 = clock::now();
      sink += r.summary.max_buff_force_N;
      build_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      run_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
    }
  }
  const double b = Median(build_us), r = Median(run_us);
  std::printf("study: %s (%zu runs x %d repeats)\n", study.c_str(), plan.rows, repeats);
  std::printf("plan (study check, nominal models, design): %.3f s\n", plan_s);
  std::printf("per-run model build: median %.2f us\n", b);
  std::printf("per-run trip:        median %.2f us\n", r);
  std::printf("build / trip:        %.2f %%\n", 100.0 * b / r);
  std::printf("(checksum %.6g)\n", sink);
  return 0;
}
