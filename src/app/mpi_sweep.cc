#include "app/mpi_sweep.h"

#include <mpi.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "sweep/sweep.h"

namespace haulsim::app {

bool LaunchedUnderMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS"})
    if (std::getenv(v)) return true;
  return false;
}

int MpiSweep(const SweepArgs& args, int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);  // only the main thread calls MPI
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int rc;
  if (std::filesystem::exists(args.output) && !args.overwrite && !args.resume) {
    if (rank == 0) std::cerr << "error: " << args.output << " exists; use --overwrite to replace it\n";
    rc = 2;
  } else if (size == 1) {
    rc = SweepCommand(args);
  } else {
    // each rank: its shard, into its own part file (no file is shared between ranks)
    SweepArgs mine = args;
    mine.output = args.output + ".rank" + std::to_string(rank);
    mine.shard = std::to_string(rank + 1) + "/" + std::to_string(size);
    mine.quiet = args.quiet || rank != 0;
    mine.report_failures = false;  // the merge reports the failed runs of every rank
    mine.mpi_rank = true;
    sweep::SweepOutcome outcome;
    rc = SweepCommand(mine, &outcome);
    // 3 is a complete part with failed runs (it merges) or a rank stopped by
    // on_failure = "abort" (it does not): the parts merge only if every one is complete
    int worst = 0, complete = outcome.complete ? 1 : 0, all_complete = 0;
    MPI_Allreduce(&rc, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(&complete, &all_complete, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    rc = worst;
    if (rank == 0 && (rc == 0 || rc == 3) && all_complete) {
      std::vector<std::string> parts;
      for (int r = 0; r < size; ++r) parts.push_back(args.output + ".rank" + std::to_string(r));
      if (std::filesystem::exists(args.output) && args.overwrite) std::filesystem::remove(args.output);
      rc = sweep::MergeSweeps(args.output, parts, false, args.quiet);  // 3 if any run failed
      if (rc == 0 || rc == 3)
        for (const std::string& p : parts) std::filesystem::remove(p);
    } else if (rank == 0) {
      std::cerr << "sweep: not every rank finished its part (exit " << rc << "); the part files " << args.output
                << ".rank* are kept: rerun the same mpirun command with --resume\n";
    }
    MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  }
  MPI_Finalize();
  return rc;
}

}  // namespace haulsim::app
