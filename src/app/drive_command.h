// `haulsim drive`: the driving simulator. A person drives the scenario's train in
// real time (or faster) at a full-screen terminal desk; the applied controls are
// recorded as a control schedule that `haulsim run` replays (docs/cli.md, "drive").
#pragma once

#include <string>
#include <vector>

namespace haulsim::app {

struct DriveArgs {
  std::string scenario;
  std::vector<std::string> overrides;  // --set, as for run
  std::string speed_up = "1";          // simulated seconds per wall second, or "max"
  std::string record;                  // control schedule CSV ("": drive-YYYYmmdd-HHMMSS.csv)
  std::string script;                  // timed key presses instead of the keyboard
};

// Returns the exit code: 0 ok, 2 bad input or refused (no terminal), 3 the trip
// diverged, 4 output error.
int DriveCommand(const DriveArgs& args);

}  // namespace haulsim::app
