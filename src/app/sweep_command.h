// `haulsim sweep`: run a study.
#pragma once

#include <string>
#include <vector>

#include "sweep/sweep.h"

namespace haulsim::app {

struct SweepArgs {
  std::string study;
  std::string output;
  int threads = 0;
  bool resume = false;
  bool overwrite = false;
  bool quiet = false;
  std::vector<std::string> overrides;
  std::string shard;  // "k/N"
  bool report_failures = true;  // false: leave the failure report to a later merge (MPI ranks)
  bool mpi_rank = false;        // a shard of an MPI run: rank 0 merges, any shard count is fine
};

// Returns the exit code (sweep::RunSweep); `outcome`, if given, tells whether the file
// (of the shard) is complete.
int SweepCommand(const SweepArgs& args, sweep::SweepOutcome* outcome = nullptr);

}  // namespace haulsim::app
