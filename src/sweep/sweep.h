// `haulsim sweep`: many trips over varied parameters, in parallel, into one HDF5 file
// that survives crashes and resumes (docs/study.md, docs/hdf5.md).
//
// Reproducibility: a run's parameters (and per-element draws) are a pure function of
// (study, seed, run index); each trip is deterministic; so /design and /results do
// not depend on thread count or schedule.
// Crash safety: the HDF5 file is created complete (design, pending statuses) and
// renamed into place before any run starts. Workers never touch it: each finished
// run is appended to a journal (OUT.h5.journal, one checksummed line per run,
// flushed and synced). One writer thread folds journal records into the HDF5 file
// every few seconds (results first, then the status that commits them). A kill can
// at worst corrupt the HDF5 file during a fold; --resume then rebuilds it from the
// design and the journal, so no completed run is lost or recomputed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/simulation.h"
#include "io/outputs.h"
#include "io/parameters.h"
#include "io/study.h"
#include "sweep/design.h"
#include "sweep/distributions.h"

namespace haulsim::sweep {

struct RunPlan {
  io::StudySpec study;
  std::string base_resolved;            // the resolved base scenario (study `set` applied)
  DesignSpec spec;
  Design design;
  std::vector<Distribution> dists;      // per parameter
  std::vector<std::string> names, units;  // /design columns
  std::size_t rows = 0;
  std::vector<double> values;           // rows x P parameter values (per-element: their mean)
  int layout_param = -1;                // index of consist.layout, -1 if none
  std::string hash;                     // identity of (study text, --set overrides, seed)
  // The models runs start from: the base scenario, one per layout of a layout
  // parameter (route and vehicle library read once, shared by all runs).
  std::vector<TrainModel> nominal;
  std::vector<io::ParameterRef> refs;   // per parameter: its binding (none for the layout)
  std::vector<std::vector<io::ParameterRef>> more_refs;  // per parameter: further paths set to the same value
  std::vector<std::vector<std::vector<std::size_t>>> elements;  // [layout][parameter]: per-element targets
  std::size_t P() const { return names.size(); }
  std::size_t LayoutOf(std::size_t run) const {
    return layout_param >= 0 ? static_cast<std::size_t>(values[run * P() + static_cast<std::size_t>(layout_param)]) : 0;
  }
};

// Builds the plan: the nominal models, the design and every run's parameter values.
// Checks every parameter against the parameter table first (path, scope, the
// distribution's support inside the allowed range, rules at the ends of the support).
// Throws io::InputError for study problems. `base_resolved`: the resolved base
// scenario to use instead of reading the study's scenario file (a stored sweep).
RunPlan MakePlan(const io::StudySpec& study, const std::string* base_resolved = nullptr);
// For --from-sweep: rebuilds a plan from the study text and base scenario stored in
// a sweep file.
RunPlan PlanFromSweepFile(const std::string& sweep_path);
// Throws io::InputError unless `path` is a sweep file (an HDF5 file with /design/values
// and /runs/status), saying what it is instead (a trip file, a TOML file, ...).
void CheckSweepFile(const std::string& path);

// Builds run k's model: a copy of its nominal model with the run's values set through
// the parameter table (no text, no files). Throws io::InputError if the values make
// an invalid model. `element_means`: per parameter, the mean of its per-element draws.
TrainModel BuildRunModel(const RunPlan& plan, std::size_t k, std::vector<double>* element_means = nullptr);

struct RunResult {
  std::size_t run = 0;
  int status = 0;                 // 1 done, -1 failed
  std::string message;
  std::vector<double> outputs;    // in plan.study.outputs order
};
RunResult ExecuteRun(const RunPlan& plan, std::size_t k);
// The named sweep output of a trip (io::OutputValue: the catalogue of io/outputs.h).
double OutputValue(const TripResult& r, const std::string& name);

struct SweepOptions {
  std::string output;
  int threads = 0;        // 0: all cores
  bool resume = false;
  bool overwrite = false;
  bool quiet = false;
  int shard = 1, shards = 1;  // run only the runs i with i % shards == shard - 1
  bool report_failures = true;  // print the failed runs by reason at the end
  bool merged_for_you = false;  // an MPI rank's shard: rank 0 merges the parts itself
};
// What a sweep invocation left in its file.
struct SweepOutcome {
  bool complete = false;  // every run (of the shard) is done or failed
  std::size_t failed = 0;
};
// Runs (or resumes) the sweep; returns the process exit code: 0 every run done; 2 bad
// input or refused file (also another sweep writing it: OUT.h5.lock is held for the
// whole sweep); 3 finished with failed runs, one or all (file and statistics
// complete), or stopped by on_failure = "abort"; 4 output error (also a journal
// record that could not be written); 130 interrupted by SIGINT, 143 by SIGTERM.
int RunSweep(const RunPlan& plan, const SweepOptions& options, SweepOutcome* outcome = nullptr);

// Joins shard files of one study into one sweep file (statistics recomputed, kept
// histories replayed). Refuses parts of another study, overlapping runs, and (unless
// allow_missing) runs no part has done. Returns the process exit code (0, or 3 when
// the merged file holds failed runs; 2 refused parts; 4 output error).
int MergeSweeps(const std::string& output, const std::vector<std::string>& parts, bool allow_missing, bool quiet);

}  // namespace haulsim::sweep
