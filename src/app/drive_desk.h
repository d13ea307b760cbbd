// The driver's desk of `haulsim drive`, without the screen: the key map, the handle
// and brake-valve positions a key moves (notches, brake-valve positions), the timed
// key script (--script) and the wall-clock pacer. Pure logic, unit-tested in
// tests/app/drive_desk_test.cc; drive_command.cc puts the screen and the trip around it.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "engine/air_brake.h"
#include "engine/controls.h"

namespace haulsim::app {

// What a key asks for.
enum class DeskAction {
  kThrottleUp,
  kThrottleDown,
  kDynamicBrakeUp,
  kDynamicBrakeDown,
  kRelease,
  kMinimumService,
  kFurtherReduction,
  kFullService,
  kEmergency,
  kIndependentUp,
  kIndependentDown,
  kPause,
  kQuit,
};

struct KeyBinding {
  char key;              // the key on the keyboard (and in a script)
  DeskAction action;
  const char* name;      // the name a script may use instead of the key
  const char* label;     // for the key map on the screen
};

// The key map, in the order shown on the screen.
const std::vector<KeyBinding>& KeyMap();
// The binding of a key character or of a name (nullptr: none).
const KeyBinding* FindKey(char key);
const KeyBinding* FindKeyName(const std::string& name);
// "w (throttle_up), s (throttle_down), ..." for messages.
std::string KeyList();

// The desk: handle notches and brake valve. Traction and dynamic brake share one
// handle (as on the locomotive and in a schedule), so one must be off before the
// other is notched up.
class DriverDesk {
 public:
  static constexpr int kNotches = 8;             // handle fraction = notch / 8
  static constexpr int kIndependentSteps = 4;    // independent brake handle = step / 4
  static constexpr double kFurtherReduction_Pa = 20e3;  // one further reduction

  explicit DriverDesk(const AirBrakeCurves& curves) : curves_(curves) {}

  // Moves the handles or the brake valve; pause and quit are the caller's. Returns ""
  // or a note for the screen when the key was refused or had no effect.
  std::string Apply(DeskAction a);

  int throttle_notch() const { return throttle_; }
  int dynamic_brake_notch() const { return dynamic_brake_; }
  int independent_step() const { return independent_; }
  double reduction_Pa() const { return reduction_Pa_; }
  bool emergency() const { return emergency_; }
  // "release", "minimum service", "service 90 kPa", "full service", "EMERGENCY"
  std::string BrakeValveName() const;
  // The controls the desk sets (what the engine applies and the record holds).
  Controls controls() const;

 private:
  AirBrakeCurves curves_;
  int throttle_ = 0, dynamic_brake_ = 0, independent_ = 0;
  double reduction_Pa_ = 0.0;
  bool emergency_ = false;
};

// One timed key press of a script: at simulated time t_s (the first driver action
// at or after it), `action`. `line` is the script line, for messages.
struct ScriptKey {
  double t_s = 0.0;
  DeskAction action = DeskAction::kQuit;
  int line = 0;
};

// Reads a key script: lines "TIME_S KEY [KEY ...]" (KEY: a key of the map or its
// name), '#' starts a comment, times in simulated seconds, never decreasing. Throws
// io::InputError naming the file, line, value and what is allowed.
std::vector<ScriptKey> ReadKeyScript(const std::string& path);

// Keeps simulated time in step with the wall clock at `speed_up` simulated seconds
// per wall second (speed_up <= 0: as fast as the machine goes). The clock is
// passed in, so it is testable.
class Pacer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Pacer(double speed_up) : speed_up_(speed_up) {}
  // Starts (or, after a pause, restarts) the pacing at simulated time t_s.
  void Anchor(double t_s, Clock::time_point now);
  // The wall time at which simulated time t_s is due. When `now` is already later
  // than that by more than kSlack, the machine is behind: the anchor moves to
  // (now, t_s), the lag is not made up, and behind() turns true.
  Clock::time_point Due(double t_s, Clock::time_point now);
  // true when the last Due found the machine behind (or within kBehindHold of it)
  bool behind() const { return behind_; }
  // Simulated seconds per wall second over the last about 2 s (0 before there is a window).
  double achieved() const { return achieved_; }
  static constexpr std::chrono::milliseconds kSlack{250};
  static constexpr std::chrono::milliseconds kBehindHold{2000};

 private:
  double speed_up_;
  Clock::time_point anchor_wall_{};
  double anchor_t_s_ = 0.0;
  bool behind_ = false;
  Clock::time_point last_behind_{};
  // achieved rate: a window start
  Clock::time_point window_wall_{};
  double window_t_s_ = 0.0;
  double achieved_ = 0.0;
};

}  // namespace haulsim::app
