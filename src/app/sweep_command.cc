#include "app/sweep_command.h"

#include <cstdio>
#include <iostream>

#include "io/input_error.h"
#include "io/hdf5_file.h"
#include "io/study.h"
#include "sweep/sweep.h"

namespace haulsim::app {

int SweepCommand(const SweepArgs& a, sweep::SweepOutcome* outcome) {
  sweep::RunPlan plan;
  try {
    plan = sweep::MakePlan(io::LoadStudy(a.study, a.overrides));
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  sweep::SweepOptions o;
  o.output = a.output;
  o.threads = a.threads;
  o.resume = a.resume;
  o.overwrite = a.overwrite;
  o.quiet = a.quiet;
  o.report_failures = a.report_failures;
  if (!a.shard.empty()) {
    int k = 0, n = 0;
    char extra = 0;
    if (std::sscanf(a.shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || n < 1 || k < 1 || k > n) {
      std::cerr << "error: --shard " << a.shard << ": expected k/N with 1 <= k <= N, e.g. --shard 2/8\n";
      return 2;
    }
    o.shard = k;
    o.shards = n;
  }
  try {
    return sweep::RunSweep(plan, o, outcome);
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace haulsim::app
