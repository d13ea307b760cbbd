// The driver's desk of `haulsim drive`: key map, notches, brake valve, key scripts
// and the wall-clock pacer (drive_desk.h).
#include "app/drive_desk.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "io/input_error.h"

namespace haulsim::app {

const std::vector<KeyBinding>& KeyMap() {
  static const std::vector<KeyBinding> map = {
      {'w', DeskAction::kThrottleUp, "throttle_up", "throttle up"},
      {'s', DeskAction::kThrottleDown, "throttle_down", "throttle down"},
      {'e', DeskAction::kDynamicBrakeUp, "db_up", "dyn brake up"},
      {'d', DeskAction::kDynamicBrakeDown, "db_down", "dyn brake down"},
      {'r', DeskAction::kRelease, "release", "release"},
      {'m', DeskAction::kMinimumService, "minimum", "minimum service"},
      {'b', DeskAction::kFurtherReduction, "further", "further reduction"},
      {'f', DeskAction::kFullService, "full", "full service"},
      {'x', DeskAction::kEmergency, "emergency", "EMERGENCY"},
      {'i', DeskAction::kIndependentUp, "independent_up", "indep. brake on"},
      {'k', DeskAction::kIndependentDown, "independent_down", "indep. brake off"},
      {'p', DeskAction::kPause, "pause", "pause/resume"},
      {'q', DeskAction::kQuit, "quit", "quit"},
  };
  return map;
}

const KeyBinding* FindKey(char key) {
  for (const KeyBinding& b : KeyMap())
    if (b.key == key) return &b;
  return nullptr;
}

const KeyBinding* FindKeyName(const std::string& name) {
  for (const KeyBinding& b : KeyMap())
    if (name == b.name) return &b;
  return nullptr;
}

std::string KeyList() {
  std::string s;
  for (const KeyBinding& b : KeyMap()) {
    if (!s.empty()) s += ", ";
    s += std::string(1, b.key) + " (" + b.name + ")";
  }
  return s;
}

std::string DriverDesk::Apply(DeskAction a) {
  switch (a) {
    case DeskAction::kThrottleUp:
      if (dynamic_brake_ > 0) return "dynamic brake is on: notch it off (d) before taking power";
      if (emergency_) return "emergency: release the brake (r) before taking power";
      if (throttle_ == kNotches) return "throttle already in notch 8";
      ++throttle_;
      return "";
    case DeskAction::kThrottleDown:
      if (throttle_ == 0) return "throttle already at idle";
      --throttle_;
      return "";
    case DeskAction::kDynamicBrakeUp:
      if (throttle_ > 0) return "throttle is open: notch it to idle (s) before the dynamic brake";
      if (dynamic_brake_ == kNotches) return "dynamic brake already in notch 8";
      ++dynamic_brake_;
      return "";
    case DeskAction::kDynamicBrakeDown:
      if (dynamic_brake_ == 0) return "dynamic brake already off";
      --dynamic_brake_;
      return "";
    case DeskAction::kRelease:
      if (reduction_Pa_ == 0.0 && !emergency_) return "brake already released";
      reduction_Pa_ = 0.0;
      emergency_ = false;
      return "";
    case DeskAction::kMinimumService:
      if (emergency_) return "emergency: release (r) first";
      if (reduction_Pa_ >= curves_.min_service_reduction_Pa) return "already applied (no graduated release): release (r) first";
      reduction_Pa_ = curves_.min_service_reduction_Pa;
      return "";
    case DeskAction::kFurtherReduction:
      if (emergency_) return "emergency: release (r) first";
      if (reduction_Pa_ == 0.0) {
        reduction_Pa_ = curves_.min_service_reduction_Pa;
        return "";
      }
      if (reduction_Pa_ >= curves_.full_service_reduction_Pa) return "already at full service";
      reduction_Pa_ = std::min(reduction_Pa_ + kFurtherReduction_Pa, curves_.full_service_reduction_Pa);
      return "";
    case DeskAction::kFullService:
      if (emergency_) return "emergency: release (r) first";
      if (reduction_Pa_ >= curves_.full_service_reduction_Pa) return "already at full service";
      reduction_Pa_ = curves_.full_service_reduction_Pa;
      return "";
    case DeskAction::kEmergency:
      if (emergency_) return "already in emergency";
      emergency_ = true;
      throttle_ = 0;  // the locomotives drop their power in an emergency
      return "";
    case DeskAction::kIndependentUp:
      if (independent_ == kIndependentSteps) return "independent brake already full";
      ++independent_;
      return "";
    case DeskAction::kIndependentDown:
      if (independent_ == 0) return "independent brake already off";
      --independent_;
      return "";
    case DeskAction::kPause:
    case DeskAction::kQuit: return "";
  }
  return "";
}

std::string DriverDesk::BrakeValveName() const {
  if (emergency_) return "EMERGENCY";
  if (reduction_Pa_ == 0.0) return "release";
  if (reduction_Pa_ == curves_.min_service_reduction_Pa) return "minimum service";
  if (reduction_Pa_ >= curves_.full_service_reduction_Pa) return "full service";
  char buf[48];
  std::snprintf(buf, sizeof buf, "service %.0f kPa", reduction_Pa_ / 1000.0);
  return buf;
}

Controls DriverDesk::controls() const {
  Controls c;
  c.traction = static_cast<double>(throttle_) / kNotches;
  c.dynamic_brake = static_cast<double>(dynamic_brake_) / kNotches;
  c.brake.reduction_Pa = reduction_Pa_;
  c.brake.emergency = emergency_;
  c.brake.independent = static_cast<double>(independent_) / kIndependentSteps;
  return c;
}

std::vector<ScriptKey> ReadKeyScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw io::InputError(path + ": cannot read the key script (" + std::strerror(errno) + ")");
  std::vector<ScriptKey> keys;
  std::string raw;
  int line = 0;
  double last_t = 0.0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string text = raw.substr(0, raw.find('#'));
    std::istringstream ls(text);
    std::string time_word;
    if (!(ls >> time_word)) continue;  // blank or comment
    const std::string where = path + ":" + std::to_string(line) + ": ";
    char* end = nullptr;
    const double t = std::strtod(time_word.c_str(), &end);
    if (end == time_word.c_str() || *end != '\0' || !std::isfinite(t) || t < 0.0)
      throw io::InputError(where + "time '" + time_word +
                           "' is not a number of simulated seconds >= 0 (a line is: TIME_S KEY [KEY ...])");
    if (t < last_t)
      throw io::InputError(where + "time " + time_word + " s is before the previous line's " +
                           std::to_string(last_t) + " s: times must not decrease");
    last_t = t;
    std::string word;
    int n = 0;
    while (ls >> word) {
      const KeyBinding* b = word.size() == 1 ? FindKey(word[0]) : FindKeyName(word);
      if (!b)
        throw io::InputError(where + "key '" + word + "' is not in the key map; allowed: " + KeyList());
      if (b->action == DeskAction::kPause)
        throw io::InputError(where + "key '" + word +
                             "': a script runs in simulated time, where a pause is nothing; leave it out");
      keys.push_back(ScriptKey{t, b->action, line});
      ++n;
    }
    if (n == 0) throw io::InputError(where + "time " + time_word + " has no key after it (a line is: TIME_S KEY [KEY ...])");
  }
  if (in.bad()) throw io::InputError(path + ": read error");
  return keys;
}

void Pacer::Anchor(double t_s, Clock::time_point now) {
  anchor_wall_ = now;
  anchor_t_s_ = t_s;
  window_wall_ = now;
  window_t_s_ = t_s;
}

Pacer::Clock::time_point Pacer::Due(double t_s, Clock::time_point now) {
  // the achieved rate over windows of about 2 s
  const double window = std::chrono::duration<double>(now - window_wall_).count();
  if (window >= 2.0) {
    achieved_ = (t_s - window_t_s_) / window;
    window_wall_ = now;
    window_t_s_ = t_s;
  }
  if (speed_up_ <= 0.0) return now;
  const auto due = anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>((t_s - anchor_t_s_) / speed_up_));
  if (now > due + kSlack) {
    // behind: do not race to make the lag up, go on from here
    behind_ = true;
    last_behind_ = now;
    anchor_wall_ = now;
    anchor_t_s_ = t_s;
    return now;
  }
  if (behind_ && now - last_behind_ > kBehindHold) behind_ = false;
  return due;
}

}  // namespace haulsim::app
