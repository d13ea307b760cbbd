#include "app/run_command.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/summary.h"
#include "engine/units.h"
#include "io/csv.h"
#include "io/hdf5_file.h"
#include "io/scenario.h"
#include "io/toml_reader.h"
#include "io/trip_file.h"
#include "sweep/sweep.h"

namespace haulsim::app {
namespace {

std::atomic<int> g_stop_signal{0};
extern "C" void OnRunStopSignal(int sig) { g_stop_signal = sig; }

// thrown from the observer when SIGINT or SIGTERM arrived: unwinds the trip, and the
// trip file writer removes its partial file
struct Interrupted {
  int signal;
};

// SIGINT and SIGTERM set g_stop_signal while it lives
class StopSignals {
 public:
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = OnRunStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// Forwards samples to the trip file (if any) and shows progress on a terminal.
class RunObserver : public TripObserver {
 public:
  RunObserver(io::TripFileWriter* writer, bool progress) : writer_(writer), progress_(progress) {}
  void OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) override {
    if (g_stop_signal) throw Interrupted{g_stop_signal};
    if (writer_) writer_->OnSample(m, s, ws);
  }
  void OnProgress(double f, const TrainState& s) override {
    if (g_stop_signal) throw Interrupted{g_stop_signal};
    if (!progress_) return;
    const int width = 30;
    const int done = static_cast<int>(f * width);
    std::fprintf(stderr, "\r  [%-*.*s] %5.1f%%  t = %7.0f s  v = %5.1f km/h", width, done,
                 "##############################", 100.0 * f, s.t_s, units::MpsToKmh(s.v[0]));
    std::fflush(stderr);
    shown_ = true;
  }
  void Clear() {
    if (shown_) std::fprintf(stderr, "\r%80s\r", "");
  }

 private:
  io::TripFileWriter* writer_;
  bool progress_;
  bool shown_ = false;
};

}  // namespace

int RunCommand(const RunArgs& a) {
  if (a.from_sweep.empty()) {
    const std::string kind = io::TomlFileKind(a.scenario);
    if (kind == "study") {
      std::cerr << "error: " << a.scenario << " is a study file, not a scenario: run the study with `haulsim sweep "
                << a.scenario << " -o OUT.h5`, or one of its runs with `haulsim run --from-sweep OUT.h5 --run K`\n";
      return 2;
    }
    if (kind == "calibration") {
      std::cerr << "error: " << a.scenario << " is a calibration file, not a scenario: run it with `haulsim calibrate "
                << a.scenario << " -o FIT.h5`\n";
      return 2;
    }
    if (kind == "hdf5") {
      std::cerr << "error: " << a.scenario << " is an HDF5 file, not a scenario TOML file"
                << " (to replay a run of a sweep file: haulsim run --from-sweep " << a.scenario << " --run K)\n";
      return 2;
    }
  }
  io::Scenario sc;
  try {
    if (!a.from_sweep.empty()) {
      // replay one run of a sweep with full histories
      const sweep::RunPlan plan = sweep::PlanFromSweepFile(a.from_sweep);
      if (a.run < 0 || static_cast<std::size_t>(a.run) >= plan.rows) {
        std::cerr << "error: --run " << a.run << ": the sweep " << a.from_sweep << " has runs 0 to " << plan.rows - 1 << "\n";
        return 2;
      }
      sc.model = sweep::BuildRunModel(plan, static_cast<std::size_t>(a.run));
      sc.path = a.from_sweep + " run " + std::to_string(a.run);
      sc.text = plan.study.text;
      sc.resolved_toml = plan.base_resolved;
      sc.layout = "(from sweep)";
    } else {
      sc = io::LoadScenario(a.scenario, io::ScenarioOptions{a.overrides});
    }
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (a.print_config) {
    std::cout << sc.resolved_toml;
    if (a.output.empty()) return 0;
  }
  if (a.output.empty()) {
    std::cerr << "error: no output file: give -o OUT.h5\n";
    return 2;
  }
  const std::filesystem::path out_dir = std::filesystem::absolute(a.output).parent_path();
  if (!std::filesystem::is_directory(out_dir)) {
    std::cerr << "error: " << a.output << ": output directory " << out_dir << " does not exist\n";
    return 4;
  }
  if (std::filesystem::is_directory(a.output)) {
    std::cerr << "error: -o " << a.output << " is a directory; give the trip file to write, e.g. "
              << (std::filesystem::path(a.output) / "trip.h5").string() << "\n";
    return 2;
  }
  StopSignals stop_signals;  // Ctrl-C or SIGTERM: the partial file is removed, OUT.h5 untouched

  TripResult r;
  double wall = 0.0;
  try {
    io::TripFileWriter writer(a.output, sc.model, io::TripFileInputs{sc.text, sc.resolved_toml, sc.path});
    RunObserver obs(sc.write_history ? &writer : nullptr, !a.quiet && isatty(STDERR_FILENO));
    const auto t0 = std::chrono::steady_clock::now();
    r = RunTrip(sc.model, &obs);
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    obs.Clear();
    if (r.status == TripStatus::kDiverged) {
      writer.Abandon();
      std::cerr << "error: " << sc.path << ": the trip failed: " << r.message << "\n"
                << "no output written to " << a.output << "\n";
      return 3;
    }
    writer.Commit(sc.model, r);
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n"
              << "no output written to " << a.output << (std::filesystem::exists(a.output) ? " (the existing file is unchanged)" : "")
              << "\n";
    return 4;
  } catch (const Interrupted& i) {
    std::cerr << "\nrun: interrupted by " << (i.signal == SIGTERM ? "SIGTERM" : "SIGINT (Ctrl-C)")
              << "; no output written to " << a.output << "\n";
    return 128 + i.signal;
  }
  if (!a.record_controls.empty()) {
    try {
      io::WriteScheduleCsv(a.record_controls, r.controls);
    } catch (const io::InputError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 4;
    }
  }
  if (!a.quiet) {
    std::cout << "scenario: " << sc.path << "  layout: " << sc.layout << "\n";
    PrintTripSummary(std::cout, sc.model, r, wall);
    std::cout << "wrote " << a.output << "\n";
  }
  return 0;
}

}  // namespace haulsim::app
