// haulsim: longitudinal train dynamics and energy analysis for heavy-haul trains.
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "app/calibrate_command.h"
#include "app/drive_command.h"
#include "app/run_command.h"
#include "app/sweep_command.h"
#ifdef HAULSIM_WITH_MPI
#include "app/mpi_sweep.h"
#endif
#include "engine/connection_batch.h"
#include "io/hdf5_file.h"
#include "io/parameters.h"
#include "sweep/statistics.h"
#include "sweep/sweep.h"

namespace {

int Main(int argc, char** argv) {
  // a write beyond `ulimit -f` fails with EFBIG (a clean error) instead of killing us
  std::signal(SIGXFSZ, SIG_IGN);
  // HAULSIM_KERNELS=scalar: the connections one by one, as on a processor without
  // AVX2 (the results are the same to the bit; for checks and side-by-side timings)
  if (const char* k = std::getenv("HAULSIM_KERNELS")) {
    const std::string v = k;
    if (v == "scalar") {
      haulsim::UseScalarConnectionKernels(true);
    } else if (!v.empty() && v != "auto") {
      std::cerr << "error: environment variable HAULSIM_KERNELS = \"" << v << "\" (allowed: auto, scalar)\n";
      return 2;
    }
  }
  CLI::App app{"haulsim " HAULSIM_VERSION ": longitudinal dynamics and energy analysis of heavy-haul trains"};
  app.require_subcommand(1);
  app.set_version_flag("--version", HAULSIM_VERSION);

  haulsim::app::RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "simulate one trip and write a trip HDF5 file");
  run_cmd->add_option("scenario", run.scenario, "scenario TOML file");
  run_cmd->add_option("-o,--output", run.output, "trip HDF5 file to write");
  run_cmd->add_option("--set", run.overrides, "override a scenario value: dotted.path=value (repeatable)");
  run_cmd->add_flag("--print-config", run.print_config, "print the fully resolved scenario as TOML");
  run_cmd->add_option("--record-controls", run.record_controls,
                      "write the applied controls as a schedule CSV that replays the run exactly");
  run_cmd->add_flag("-q,--quiet", run.quiet, "no progress or summary");
  run_cmd->add_option("--from-sweep", run.from_sweep, "replay one run of a sweep file (with --run K)");
  CLI::Option* run_opt = run_cmd->add_option("--run", run.run, "the run index to replay with --from-sweep");

  haulsim::app::SweepArgs sw;
  CLI::App* sweep_cmd = app.add_subcommand("sweep", "run a study: many trips over varied parameters, in parallel");
  sweep_cmd->add_option("study", sw.study, "study TOML file")->required();
  sweep_cmd->add_option("-o,--output", sw.output, "sweep HDF5 file to write")->required();
  sweep_cmd->add_option("--threads", sw.threads, "worker threads (default: all cores)");
  sweep_cmd->add_flag("--resume", sw.resume, "continue an interrupted sweep in the same file");
  sweep_cmd->add_flag("--overwrite", sw.overwrite, "replace an existing sweep file");
  sweep_cmd->add_option("--set", sw.overrides, "override a study value: dotted.path=value (repeatable)");
  sweep_cmd->add_flag("-q,--quiet", sw.quiet, "no progress");
  sweep_cmd->add_option("--shard", sw.shard, "run only shard k of N (k from 1), e.g. for Slurm job arrays");

  std::string merge_out;
  std::vector<std::string> merge_parts;
  bool merge_allow = false, merge_quiet = false;
  CLI::App* merge_cmd = app.add_subcommand("merge", "join the shard files of one sweep into one file");
  merge_cmd->add_option("output", merge_out, "merged sweep HDF5 file to write")->required();
  merge_cmd->add_option("parts", merge_parts, "shard files (haulsim sweep --shard k/N)")->required();
  merge_cmd->add_flag("--allow-missing", merge_allow, "merge even if some runs are in no part");
  merge_cmd->add_flag("-q,--quiet", merge_quiet, "no messages");

  std::string stats_file;
  haulsim::sweep::StatsOptions stats_opt;
  CLI::App* stats_cmd = app.add_subcommand(
      "stats", "compute and print the statistics and sensitivity of a sweep file (read-only unless --write)");
  stats_cmd->add_option("file", stats_file, "sweep HDF5 file (the contract layout)")->required();
  stats_cmd->add_option("--csv", stats_opt.csv_dir, "also write one CSV per table into this directory");
  stats_cmd->add_flag("--write", stats_opt.write, "also store /statistics and /sensitivity in the file (replacing them)");

  haulsim::app::CalibrateArgs cal;
  CLI::App* cal_cmd = app.add_subcommand("calibrate", "fit the draft gear or the air brake to measured tests (Ceres)");
  cal_cmd->add_option("calibration", cal.calibration, "calibration TOML file")->required();
  cal_cmd->add_option("-o,--output", cal.output, "fit HDF5 file to write (and OUT.params.toml beside it)")->required();
  cal_cmd->add_option("--threads", cal.threads, "threads over the starts (default: the file's, or all cores)");
  cal_cmd->add_flag("-q,--quiet", cal.quiet, "no progress and no solver summary");

  haulsim::app::DriveArgs drive;
  CLI::App* drive_cmd = app.add_subcommand(
      "drive", "drive the scenario's train in real time at a terminal desk; the controls replay with run");
  drive_cmd->add_option("scenario", drive.scenario, "scenario TOML file")->required();
  drive_cmd->add_option("--speed-up", drive.speed_up,
                        "simulated seconds per wall second (default 1: real time), or max");
  drive_cmd->add_option("--record", drive.record,
                        "control schedule CSV to write (default drive-YYYYmmdd-HHMMSS.csv, UTC)");
  drive_cmd->add_option("--script", drive.script, "timed key presses (TIME_S KEY per line) instead of the keyboard");
  drive_cmd->add_option("--set", drive.overrides, "override a scenario value: dotted.path=value (repeatable)");

  std::string params_prefix;
  bool params_markdown = false;
  CLI::App* params_cmd =
      app.add_subcommand("params", "list the parameter table: every number a scenario, sweep or calibration can set");
  params_cmd->add_option("prefix", params_prefix, "show only paths that start with this, e.g. draft_gears or air_brake");
  params_cmd->add_flag("--markdown", params_markdown, "print the table as docs/parameters.md");

  if (argc <= 1) {  // a bare `haulsim`: the usage, as a usage error
    std::cerr << app.help() << "\nerror: give a subcommand (run, drive, sweep, merge, stats, calibrate, params)\n";
    return static_cast<int>(CLI::ExitCodes::RequiredError);
  }
  CLI11_PARSE(app, argc, argv);
  if (*cal_cmd) return haulsim::app::CalibrateCommand(cal);
  if (*drive_cmd) return haulsim::app::DriveCommand(drive);
  if (*params_cmd) {
    if (params_markdown) {
      std::fputs(haulsim::io::ParameterTableMarkdown().c_str(), stdout);
      return 0;
    }
    const std::string table = haulsim::io::FormatParameterTable(params_prefix);
    if (table.empty()) {
      std::fprintf(stderr,
                   "error: no parameter path starts with '%s' (the sections are vehicle_types, draft_gears, air_brake, "
                   "initial, driving.auto and solver)\n",
                   params_prefix.c_str());
      return 2;
    }
    std::fputs(table.c_str(), stdout);
    return 0;
  }
  if (*run_cmd) {
    if (run.scenario.empty() == run.from_sweep.empty()) {
      std::fprintf(stderr, "error: give a scenario file or --from-sweep FILE --run K\n");
      return 2;
    }
    if (!run.from_sweep.empty() && run_opt->count() == 0) {
      std::fprintf(stderr, "error: --from-sweep %s needs --run K: the index (from 0) of the run to replay\n",
                   run.from_sweep.c_str());
      return 2;
    }
    if (!run.from_sweep.empty() && !run.overrides.empty()) {
      // a replayed run takes the sweep's values exactly; an override would be silently
      // dropped or give a run the sweep never made
      std::fprintf(stderr,
                   "error: --set %s: not allowed with --from-sweep %s (the run replays the sweep's values exactly); "
                   "to change a value, run the scenario with --set, or add it to the study's set and run the sweep\n",
                   run.overrides.front().c_str(), run.from_sweep.c_str());
      return 2;
    }
    if (run.from_sweep.empty() && run_opt->count() > 0) {
      std::fprintf(stderr, "error: --run is only for --from-sweep FILE (replaying run K of a sweep)\n");
      return 2;
    }
    return haulsim::app::RunCommand(run);
  }
  if (*sweep_cmd) {
#ifdef HAULSIM_WITH_MPI
    if (haulsim::app::LaunchedUnderMpi()) return haulsim::app::MpiSweep(sw, &argc, &argv);
#endif
    return haulsim::app::SweepCommand(sw);
  }
  if (*merge_cmd) {
    for (const std::string& part : merge_parts) {
      try {
        haulsim::sweep::CheckSweepFile(part);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "error: merge: %s\n", e.what());
        return 2;
      }
    }
    return haulsim::sweep::MergeSweeps(merge_out, merge_parts, merge_allow, merge_quiet);
  }
  if (*stats_cmd) {
    try {
      haulsim::sweep::CheckSweepFile(stats_file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: stats: %s\n", e.what());
      return 2;
    }
    try {
      return haulsim::sweep::ComputeStatistics(stats_file, stats_opt);
    } catch (const haulsim::io::Hdf5Error& e) {  // the file checked out as a sweep file: writing failed
      std::fprintf(stderr, "error: %s: %s\n", stats_file.c_str(), e.what());
      return 4;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s: %s\n", stats_file.c_str(), e.what());
      return 2;
    }
  }
  return 1;
}

}  // namespace

int Finish(int rc) {
  // a file whose close failed (a full disk) is still open in HDF5, which would crash
  // closing it at exit: leave without HDF5's exit handler then
  if (haulsim::io::Hdf5ObjectsLeftOpen()) {
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(rc);
  }
  return rc;
}

int main(int argc, char** argv) {
  try {
    return Finish(Main(argc, argv));
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return Finish(4);
  } catch (const std::exception& e) {  // a last resort: every expected error is caught nearer its cause
    std::cerr << "error: " << e.what() << "\n";
    return Finish(4);
  }
}
