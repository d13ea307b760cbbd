#include "app/sweep_command.h"

#include <charconv>
#include <cstdio>
#include <iostream>
#include <new>
#include <stdexcept>

#include "io/input_error.h"
#include "io/hdf5_file.h"
#include "io/study.h"
#include "io/toml_reader.h"
#include "sweep/sweep.h"

namespace haulsim::app {
namespace {

// "k/N" with 1 <= k <= N (whole decimal numbers that fit an int); false otherwise
bool ParseShard(const std::string& s, int& k, int& n) {
  const auto slash = s.find('/');
  if (slash == std::string::npos) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  const auto r1 = std::from_chars(b, b + slash, k);
  if (r1.ec != std::errc() || r1.ptr != b + slash) return false;
  const auto r2 = std::from_chars(b + slash + 1, e, n);
  if (r2.ec != std::errc() || r2.ptr != e) return false;
  return n >= 1 && k >= 1 && k <= n;
}

}  // namespace

int SweepCommand(const SweepArgs& a, sweep::SweepOutcome* outcome) {
  const std::string kind = io::TomlFileKind(a.study);
  if (kind == "scenario") {
    std::cerr << "error: " << a.study << " is a scenario file, not a study: run one trip with `haulsim run " << a.study
              << " -o OUT.h5`, or name it as `scenario = \"...\"` in a study file (docs/study.md)\n";
    return 2;
  }
  if (kind == "calibration" || kind == "hdf5") {
    std::cerr << "error: " << a.study << " is "
              << (kind == "hdf5" ? "an HDF5 file" : "a calibration file (use `haulsim calibrate`)")
              << ", not a study TOML file\n";
    return 2;
  }
  int k = 1, n = 1;
  if (!a.shard.empty() && !ParseShard(a.shard, k, n)) {
    std::cerr << "error: --shard " << a.shard << ": expected k/N with 1 <= k <= N (whole numbers up to 2147483647), "
              << "e.g. --shard 2/8\n";
    return 2;
  }
  sweep::RunPlan plan;
  try {
    plan = sweep::MakePlan(io::LoadStudy(a.study, a.overrides));
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: " << a.study << ": the design does not fit in memory; use fewer runs (samples, grid_levels "
              << "or a parameter's levels)\n";
    return 2;
  } catch (const std::length_error&) {
    std::cerr << "error: " << a.study << ": the design is too large to hold in memory; use fewer runs (samples, "
              << "grid_levels or a parameter's levels)\n";
    return 2;
  }
  if (!a.shard.empty() && !a.mpi_rank && static_cast<std::size_t>(n) > plan.rows) {
    std::cerr << "error: --shard " << a.shard << ": the study has " << plan.rows << " runs, so N can be at most "
              << plan.rows << " (a shard holds the runs i with i % N = k - 1)\n";
    return 2;
  }
  sweep::SweepOptions o;
  o.output = a.output;
  o.threads = a.threads;
  o.resume = a.resume;
  o.overwrite = a.overwrite;
  o.quiet = a.quiet;
  o.report_failures = a.report_failures;
  o.merged_for_you = a.mpi_rank;
  o.shard = k;
  o.shards = n;
  try {
    return sweep::RunSweep(plan, o, outcome);
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace haulsim::app
