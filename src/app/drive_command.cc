// `haulsim drive`: the driving simulator (docs/cli.md, "drive").
//
// Two threads. The physics thread runs RunTrip with driving.mode = kExternal; at every
// driver action (the control grid, every driving.auto.control_interval_s of simulated
// time) the engine calls DriveSession::OnControl, which paces the trip against the
// wall clock (sleeps when ahead, says so when behind), applies the key presses that
// arrived (keyboard or --script), hands the desk's controls back and publishes a
// snapshot of the state. The main thread draws the snapshot with ncurses about ten
// times a second and reads the keyboard; drawing never holds the physics up. Key
// presses take effect at the next driver action, and the engine records the
// controls at that instant, so the record replays the same steps in `haulsim run`.
// Without a terminal, a drive with --script runs headless (no screen, same physics).
#include "app/drive_command.h"

#include <curses.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "app/drive_desk.h"
#include "app/summary.h"
#include "engine/simulation.h"
#include "engine/units.h"
#include "io/csv.h"
#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/scenario.h"
#include "io/toml_reader.h"

namespace haulsim::app {
namespace {

constexpr double kCouplerCriterion_N = 2250e3;                    // the studies' force limit
constexpr double kAccelerationCriterion_mps2 = units::kGravity_mps2;  // the studies' 1 g
constexpr double kArrivalZone_m = 2000.0;  // at rest this near the route end: arrived
// the desk's lines above the key map (title to the note line); the key map below takes
// 4 lines at 100 columns, so the smallest screen is 100 x 35
constexpr int kMinColumns = 100, kDeskLines = 31;
constexpr double kProfileAhead_m = 5000.0;

std::atomic<int> g_drive_signal{0};
extern "C" void OnDriveSignal(int sig) { g_drive_signal = sig; }

// What the screen shows, copied out of the physics thread at every driver action.
struct Snapshot {
  bool valid = false;
  double t_s = 0.0, front_m = 0.0, speed_mps = 0.0;
  double limit_mps = 0.0;                       // lowest limit under the train
  double next_limit_mps = -1.0, next_limit_at_m = 0.0;  // the next change ahead of the lead
  double overspeed_mps = 0.0;                   // largest excess of a vehicle over its limit
  std::vector<double> coupler_N;
  double accel_now_mps2 = 0.0, accel_max_mps2 = 0.0;
  double draft_peak_N = 0.0, buff_peak_N = 0.0;   // at driver actions so far
  double bp_Pa[3] = {0, 0, 0}, cyl_Pa[3] = {0, 0, 0};  // head, middle, tail
  bool bp_emergency[3] = {false, false, false};
  double traction_J = 0.0, regenerated_J = 0.0, dissipated_J = 0.0;
  int throttle = 0, dynamic_brake = 0, independent = 0;
  std::string valve = "release";
  bool behind = false;
  double achieved = 0.0;
  std::string note;           // the last refused key, or a message
  std::size_t script_left = 0;
};

// One row of the drive log (at every output sample): what the replay is checked against.
struct LogRow {
  double t_s, front_m, lead_speed_mps, max_coupler_N, min_coupler_N, max_abs_accel_mps2;
};

class DriveSession : public TripObserver {
 public:
  DriveSession(const TrainModel& m, double speed_up, std::vector<ScriptKey> script)
      : desk_(m.air_brake.curves), pacer_(speed_up), script_(std::move(script)) {}

  // physics thread -----------------------------------------------------------------
  bool OnControl(const TrainModel& m, const TrainState& s, const Workspace& ws, Controls& controls) override {
    std::unique_lock<std::mutex> lk(mu_);
    if (!anchored_) {
      pacer_.Anchor(s.t_s, Clock::now());
      anchored_ = true;
    }
    // pause (the user's, or a terminal too small to show the desk), then the wall clock
    for (;;) {
      if (quit_ || g_drive_signal) break;
      if (Paused()) {
        Publish(m, s, ws);
        cv_.wait_for(lk, std::chrono::milliseconds(200), [&] { return quit_ || !Paused(); });
        pacer_.Anchor(s.t_s, Clock::now());
        continue;
      }
      const auto now = Clock::now();
      const auto due = pacer_.Due(s.t_s, now);
      if (due <= now) break;
      if (!cv_.wait_until(lk, due, [&] { return quit_ || Paused() || g_drive_signal != 0; })) break;
    }
    if (g_drive_signal) quit_ = true;
    // key presses: the script's that are due, then the keyboard's
    while (next_key_ < script_.size() && script_[next_key_].t_s <= s.t_s + 1e-9) Press(script_[next_key_++].action);
    while (!keyboard_.empty()) {
      Press(keyboard_.front());
      keyboard_.pop_front();
    }
    if (!quit_) controls = desk_.controls();
    // arrival: the train has run and stands, power off, near the route end
    for (double v : s.v) max_speed_mps_ = std::max(max_speed_mps_, std::abs(v));
    const double front = s.x[0] + 0.5 * m.length_m[0];
    bool at_rest = true;
    for (double v : s.v) at_rest = at_rest && std::abs(v) <= 0.01;
    if (!quit_ && at_rest && max_speed_mps_ > 0.1 && desk_.throttle_notch() == 0 &&
        m.route.end_m() - front <= kArrivalZone_m) {
      arrived_ = true;
    }
    Publish(m, s, ws);
    return !(quit_ || arrived_);
  }

  void OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) override {
    double fmax = -INFINITY, fmin = INFINITY, amax = 0.0;
    for (double f : ws.coupler_N) {
      fmax = std::max(fmax, f);
      fmin = std::min(fmin, f);
    }
    if (ws.coupler_N.empty()) fmax = fmin = 0.0;
    for (double a : ws.accel_mps2) amax = std::max(amax, std::abs(a));
    log_.push_back(LogRow{s.t_s, s.x[0] + 0.5 * m.length_m[0], s.v[0], fmax, fmin, amax});
  }

  void OnProgress(double fraction, const TrainState& s) override {
    if (!headless_progress_) return;
    const auto now = Clock::now();
    if (now - last_progress_ < std::chrono::seconds(10)) return;
    last_progress_ = now;
    std::fprintf(stderr, "drive: t = %7.0f s  %5.1f %% of the route  v = %5.1f km/h\n", s.t_s, 100.0 * fraction,
                 units::MpsToKmh(s.v[0]));
  }

  // main (screen) thread ------------------------------------------------------------
  void PushKey(DeskAction a) {
    std::lock_guard<std::mutex> lk(mu_);
    if (a == DeskAction::kQuit) {
      quit_ = true;
    } else if (a == DeskAction::kPause) {
      user_paused_ = !user_paused_;
    } else {
      keyboard_.push_back(a);
    }
    cv_.notify_all();
  }
  void SetTooSmall(bool small) {
    std::lock_guard<std::mutex> lk(mu_);
    if (small != too_small_) cv_.notify_all();
    too_small_ = small;
  }
  void Note(const std::string& note) {
    std::lock_guard<std::mutex> lk(mu_);
    snap_.note = note;
  }
  void Wake() { cv_.notify_all(); }
  Snapshot Snap() const {
    std::lock_guard<std::mutex> lk(mu_);
    return snap_;
  }
  bool user_paused() const {
    std::lock_guard<std::mutex> lk(mu_);
    return user_paused_;
  }
  void set_headless_progress(bool on) { headless_progress_ = on; }

  // after the trip ------------------------------------------------------------------
  bool arrived() const { return arrived_; }
  bool quit() const { return quit_; }
  const std::vector<LogRow>& log() const { return log_; }

 private:
  using Clock = std::chrono::steady_clock;
  bool Paused() const { return user_paused_ || too_small_; }

  void Press(DeskAction a) {
    if (a == DeskAction::kQuit) {
      quit_ = true;
      return;
    }
    if (a == DeskAction::kPause) return;
    const std::string why = desk_.Apply(a);
    snap_.note = why;
  }

  // the state for the screen (called with mu_ held)
  void Publish(const TrainModel& m, const TrainState& s, const Workspace& ws) {
    Snapshot& p = snap_;
    const std::size_t n = m.n_vehicles();
    p.valid = true;
    p.t_s = s.t_s;
    p.front_m = s.x[0] + 0.5 * m.length_m[0];
    p.speed_mps = s.v[0];
    const double rear = s.x[n - 1] - 0.5 * m.length_m[n - 1];
    p.limit_mps = m.route.MinSpeedLimit(rear, p.front_m);
    p.next_limit_mps = -1.0;
    const auto& pts = m.route.points();
    const double lead_limit = m.route.SpeedLimit(p.front_m);
    for (std::size_t k = m.route.Segment(p.front_m) + 1; k < pts.size(); ++k) {
      if (pts[k].position_m > p.front_m && pts[k].speed_limit_mps != lead_limit) {
        p.next_limit_mps = pts[k].speed_limit_mps;
        p.next_limit_at_m = pts[k].position_m;
        break;
      }
    }
    p.overspeed_mps = -INFINITY;
    for (std::size_t i = 0; i < n; ++i)
      p.overspeed_mps = std::max(p.overspeed_mps, std::abs(s.v[i]) - m.route.SpeedLimit(s.x[i]));
    p.coupler_N = ws.coupler_N;
    p.accel_now_mps2 = 0.0;
    for (double a : ws.accel_mps2) p.accel_now_mps2 = std::max(p.accel_now_mps2, std::abs(a));
    p.accel_max_mps2 = std::max(p.accel_max_mps2, p.accel_now_mps2);
    for (double f : ws.coupler_N) {
      p.draft_peak_N = std::max(p.draft_peak_N, f);
      p.buff_peak_N = std::max(p.buff_peak_N, -f);
    }
    // brake pipe: the reduction each valve has seen (a new command reaches vehicle i
    // after its signal delay), and the cylinder pressures
    if (s.brake.command_time_s != seen_command_time_s_) {
      previous_command_ = seen_command_;
      seen_command_ = s.brake.command;
      seen_command_time_s_ = s.brake.command_time_s;
    }
    const std::size_t at[3] = {0, n / 2, n - 1};
    for (int j = 0; j < 3; ++j) {
      const std::size_t i = at[j];
      const bool reached = s.brake.command_time_s >= 0.0 && i < s.brake.cylinders.size() &&
                           s.t_s >= s.brake.command_time_s + s.brake.cylinders[i].delay_s;
      const BrakeCommand& c = reached ? seen_command_ : previous_command_;
      p.bp_emergency[j] = c.emergency;
      p.bp_Pa[j] = c.emergency ? m.air_brake.curves.brake_pipe_pressure_Pa : c.reduction_Pa;
      p.cyl_Pa[j] = i < ws.brake_pressure_Pa.size() ? ws.brake_pressure_Pa[i] : 0.0;
    }
    p.traction_J = s.work.traction;
    p.regenerated_J = s.work.dynamic_brake;
    p.dissipated_J = s.work.propulsion + s.work.curving + s.work.air_brake + s.work.gear;
    p.throttle = desk_.throttle_notch();
    p.dynamic_brake = desk_.dynamic_brake_notch();
    p.independent = desk_.independent_step();
    p.valve = desk_.BrakeValveName();
    p.behind = pacer_.behind();
    p.achieved = pacer_.achieved();
    p.script_left = script_.size() - next_key_;
  }

  DriverDesk desk_;
  Pacer pacer_;
  std::vector<ScriptKey> script_;
  std::size_t next_key_ = 0;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<DeskAction> keyboard_;
  bool quit_ = false, user_paused_ = false, too_small_ = false, arrived_ = false, anchored_ = false;
  Snapshot snap_;
  double max_speed_mps_ = 0.0;
  BrakeCommand seen_command_, previous_command_;
  double seen_command_time_s_ = -1.0;

  std::vector<LogRow> log_;
  bool headless_progress_ = false;
  Clock::time_point last_progress_{};
};

// ---- the screen ----------------------------------------------------------------------

enum Colour : short { kGreen = 1, kYellow = 2, kRed = 3, kHeading = 4 };

class Screen {
 public:
  Screen(const TrainModel& m, const std::string& title, const std::string& speed_label, bool script)
      : m_(m), title_(title), speed_label_(speed_label), script_(script) {}

  // Draws the whole screen; returns false when the terminal is too small (then only
  // that message is drawn).
  bool Draw(const Snapshot& p, bool paused) {
    erase();
    int rows = 0, cols = 0;
    getmaxyx(stdscr, rows, cols);
    if (cols < kMinColumns || rows < MinLines(cols)) {
      DrawTooSmall(rows, cols);
      refresh();
      return false;
    }
    if (!p.valid) {
      mvprintw(1, 2, "haulsim drive: starting ...");
      refresh();
      return true;
    }
    using namespace units;
    int y = 0;
    // title line
    attron(A_REVERSE);
    mvhline(y, 0, ' ', cols);
    const int h = static_cast<int>(p.t_s / 3600.0), mi = static_cast<int>(std::fmod(p.t_s, 3600.0) / 60.0);
    const double sec = std::fmod(p.t_s, 60.0);
    char status[160];
    std::snprintf(status, sizeof status, " t %d:%02d:%04.1f  %s (achieved x%.1f)  %s ", h, mi, sec,
                  speed_label_.c_str(), p.achieved, paused ? "PAUSED" : (script_ ? "SCRIPT" : "RUNNING"));
    mvprintw(y, 1, "haulsim drive  %.*s", std::max(10, cols - 70), title_.c_str());
    mvprintw(y, std::max(0, cols - static_cast<int>(std::strlen(status)) - 1), "%s", status);
    attroff(A_REVERSE);
    y += 2;

    // speed
    const bool over = p.overspeed_mps > 0.0;
    Heading(y, "SPEED");
    if (over) attron(COLOR_PAIR(kRed) | A_BOLD);
    mvprintw(y, 14, "%6.1f km/h", MpsToKmh(p.speed_mps));
    if (over) attroff(COLOR_PAIR(kRed) | A_BOLD);
    printw("   limit %3.0f km/h", MpsToKmh(p.limit_mps));
    if (p.next_limit_mps >= 0.0)
      printw("   next %3.0f km/h in %.2f km", MpsToKmh(p.next_limit_mps), (p.next_limit_at_m - p.front_m) / 1000.0);
    else
      printw("   no further change of limit");
    ++y;
    SpeedBar(y, 14, 60, p);
    y += 2;

    // position
    Heading(y, "POSITION");
    mvprintw(y, 14, "%8.3f km   to go %8.3f km   (route %.3f to %.3f km)", p.front_m / 1000.0,
             (m_.route.end_m() - p.front_m) / 1000.0, m_.route.start_m() / 1000.0, m_.route.end_m() / 1000.0);
    y += 2;

    // handles and brakes
    Heading(y, "THROTTLE");
    mvprintw(y, 14, "notch %d/%d ", p.throttle, DriverDesk::kNotches);
    NotchBar(p.throttle, kGreen);
    mvprintw(y, 50, "DYN BRAKE  notch %d/%d ", p.dynamic_brake, DriverDesk::kNotches);
    NotchBar(p.dynamic_brake, kYellow);
    ++y;
    Heading(y, "BRAKE VALVE");
    if (p.valve == "EMERGENCY") attron(COLOR_PAIR(kRed) | A_BOLD);
    mvprintw(y, 14, "%-18s", p.valve.c_str());
    if (p.valve == "EMERGENCY") attroff(COLOR_PAIR(kRed) | A_BOLD);
    mvprintw(y, 50, "INDEPENDENT  %d/%d", p.independent, DriverDesk::kIndependentSteps);
    ++y;
    Heading(y, "BRAKE PIPE");
    mvprintw(y, 14, "reduction kPa  head %5.0f%s  middle %5.0f%s  tail %5.0f%s", p.bp_Pa[0] / 1000.0,
             p.bp_emergency[0] ? "E" : " ", p.bp_Pa[1] / 1000.0, p.bp_emergency[1] ? "E" : " ", p.bp_Pa[2] / 1000.0,
             p.bp_emergency[2] ? "E" : " ");
    ++y;
    Heading(y, "CYLINDER");
    mvprintw(y, 14, "pressure kPa   head %5.0f   middle %5.0f   tail %5.0f", p.cyl_Pa[0] / 1000.0,
             p.cyl_Pa[1] / 1000.0, p.cyl_Pa[2] / 1000.0);
    y += 2;

    // the track ahead
    y = Profile(y, p);
    ++y;

    // coupler forces
    y = CouplerStrip(y, cols, p);
    ++y;

    // acceleration and energy
    Heading(y, "ACCEL");
    const bool a_over = p.accel_now_mps2 > kAccelerationCriterion_mps2;
    if (a_over) attron(COLOR_PAIR(kRed) | A_BOLD);
    mvprintw(y, 14, "max now %.3f m/s2", p.accel_now_mps2);
    if (a_over) attroff(COLOR_PAIR(kRed) | A_BOLD);
    printw("   trip max %.3f m/s2   (criterion %.2f m/s2 = 1 g)", p.accel_max_mps2, kAccelerationCriterion_mps2);
    ++y;
    Heading(y, "ENERGY");
    mvprintw(y, 14, "traction %9.1f kWh   regenerated %9.1f kWh   dissipated %9.1f kWh", JToKwh(p.traction_J),
             JToKwh(p.regenerated_J), JToKwh(p.dissipated_J));
    y += 2;

    // warnings
    std::string warn;
    if (over) warn += Format("OVERSPEED +%.1f km/h   ", MpsToKmh(p.overspeed_mps));
    double fmax = 0.0;
    for (double f : p.coupler_N) fmax = std::max(fmax, std::abs(f));
    if (fmax > kCouplerCriterion_N) warn += Format("COUPLER FORCE %.0f kN > 2250 kN   ", fmax / 1000.0);
    if (a_over) warn += "ACCELERATION > 1 g   ";
    if (p.behind) warn += Format("CANNOT KEEP UP: running at x%.1f   ", p.achieved);
    if (!warn.empty()) {
      attron(COLOR_PAIR(kRed) | A_BOLD | A_REVERSE);
      mvaddnstr(y, 1, (" " + warn).c_str(), cols - 2);  // cut at the edge, never wrapped
      attroff(COLOR_PAIR(kRed) | A_BOLD | A_REVERSE);
    }
    ++y;
    if (!p.note.empty()) mvaddnstr(y, 1, ("note: " + p.note).c_str(), cols - 2);

    // key map at the bottom
    KeyMapLines(rows - KeyMapHeight(cols), cols);
    if (script_) {
      attron(A_REVERSE);
      mvprintw(rows - KeyMapHeight(cols), cols - 30, "script: %zu key(s) to come", p.script_left);
      attroff(A_REVERSE);
    }
    refresh();
    return true;
  }

 private:
  static std::string Format(const char* f, double a) {
    char b[128];
    std::snprintf(b, sizeof b, f, a);
    return b;
  }
  void Heading(int y, const char* text) {
    attron(COLOR_PAIR(kHeading) | A_BOLD);
    mvprintw(y, 1, "%s", text);
    attroff(COLOR_PAIR(kHeading) | A_BOLD);
  }
  void NotchBar(int notch, short colour) {
    addch('[');
    attron(COLOR_PAIR(colour));
    for (int k = 0; k < DriverDesk::kNotches; ++k) addch(k < notch ? '#' : '.');
    attroff(COLOR_PAIR(colour));
    addch(']');
  }
  void SpeedBar(int y, int x, int width, const Snapshot& p) {
    const double top = std::max(1.0, 1.25 * std::max(p.limit_mps, std::abs(p.speed_mps)));
    const int fill = static_cast<int>(std::lround(width * std::abs(p.speed_mps) / top));
    const int mark = static_cast<int>(std::lround(width * p.limit_mps / top));
    mvaddch(y, x - 1, '[');
    for (int k = 0; k < width; ++k) {
      const bool beyond = k >= mark;
      if (k == mark) {
        attron(A_BOLD);
        addch('|');
        attroff(A_BOLD);
        continue;
      }
      if (k < fill) {
        const short c = beyond ? kRed : kGreen;
        attron(COLOR_PAIR(c));
        addch('=');
        attroff(COLOR_PAIR(c));
      } else {
        addch(' ');
      }
    }
    addch(']');
    printw(" | = limit");
  }
  int Profile(int y, const Snapshot& p) {
    using namespace units;
    const int width = 60, height = 4;
    const double start = p.front_m;
    const double span = std::min(kProfileAhead_m, std::max(0.0, m_.route.end_m() - start));
    Heading(y, "AHEAD");
    const double g_now = m_.route.Grade(start) * 1000.0;
    double g_min = g_now, g_max = g_now;
    std::vector<double> z(width);
    for (int k = 0; k < width; ++k) {
      const double s = start + span * k / (width - 1);
      z[k] = m_.route.Elevation(s);
      const double g = m_.route.Grade(s) * 1000.0;
      g_min = std::min(g_min, g);
      g_max = std::max(g_max, g);
    }
    mvprintw(y, 14, "next %.1f km: grade now %+.1f per mille, ahead %+.1f to %+.1f; rise %+.0f m", span / 1000.0, g_now,
             g_min, g_max, z.back() - z.front());
    ++y;
    const double zmin = *std::min_element(z.begin(), z.end()), zmax = *std::max_element(z.begin(), z.end());
    const double zr = std::max(zmax - zmin, 1.0);
    for (int row = 0; row < height; ++row) {
      const double level = zmin + zr * (height - 1 - row + 0.5) / height;
      if (row == 0 || row == height - 1) mvprintw(y + row, 2, "%6.0f m", row == 0 ? zmax : zmin);
      move(y + row, 14);
      for (int k = 0; k < width; ++k) addch(z[k] >= level ? '#' : ' ');
    }
    y += height;
    // curves and speed limits along the same span
    mvprintw(y, 3, "curves");
    move(y, 14);
    for (int k = 0; k < width; ++k) {
      const double r = m_.route.CurveRadius(start + span * k / (width - 1));
      addch(r <= 0.0 ? '-' : (r < 600.0 ? 'C' : 'c'));
    }
    printw("  C: R<600 m  c: R>=600 m");
    ++y;
    mvprintw(y, 3, "limits");
    move(y, 14);
    double shown = -1.0;
    std::string lim(width, ' ');
    for (int k = 0; k < width; ++k) {
      const double v = m_.route.SpeedLimit(start + span * k / (width - 1));
      if (v != shown) {
        const std::string t = Format("%.0f", MpsToKmh(v));
        for (std::size_t c = 0; c < t.size() && k + c < lim.size(); ++c) lim[k + c] = t[c];
        shown = v;
      }
    }
    printw("%s  km/h", lim.c_str());
    return y + 1;
  }
  int CouplerStrip(int y, int cols, const Snapshot& p) {
    const std::size_t nc = p.coupler_N.size();
    Heading(y, "COUPLERS");
    double dmax = 0.0, bmax = 0.0;
    int di = -1, bi = -1;
    for (std::size_t i = 0; i < nc; ++i) {
      if (p.coupler_N[i] > dmax) dmax = p.coupler_N[i], di = static_cast<int>(i);
      if (-p.coupler_N[i] > bmax) bmax = -p.coupler_N[i], bi = static_cast<int>(i);
    }
    mvprintw(y, 14, "draft %5.0f kN (conn %d)  buff %5.0f kN (conn %d)  trip peaks %.0f / %.0f kN", dmax / 1000.0,
             di, bmax / 1000.0, bi, p.draft_peak_N / 1000.0, p.buff_peak_N / 1000.0);
    ++y;
    if (nc == 0) return y;
    const int width = static_cast<int>(std::min<std::size_t>(nc, static_cast<std::size_t>(cols - 30)));
    // levels: the fraction of the criterion each character stands for (then '@')
    static const double kThresholds[] = {0.02, 0.05, 0.10, 0.20, 0.35, 0.50, 0.75};
    static const char kLevels[] = " .:-=+*#";
    for (int row = 0; row < 2; ++row) {
      mvprintw(y + row, 3, row == 0 ? "draft" : "buff");
      move(y + row, 14);
      for (int k = 0; k < width; ++k) {
        const std::size_t a = nc * k / width, b = std::max(a + 1, nc * (k + 1) / width);
        double f = 0.0;
        for (std::size_t i = a; i < b; ++i) f = std::max(f, row == 0 ? p.coupler_N[i] : -p.coupler_N[i]);
        const double u = f / kCouplerCriterion_N;
        int level = 0;
        for (double th : kThresholds) level += u >= th ? 1 : 0;
        const char ch = u > 1.0 ? '@' : kLevels[level];
        const short c = u > 1.0 ? kRed : (u > 0.5 ? kYellow : kGreen);
        attron(COLOR_PAIR(c) | (u > 1.0 ? A_BOLD : 0));
        addch(static_cast<chtype>(ch));
        attroff(COLOR_PAIR(c) | (u > 1.0 ? A_BOLD : 0));
      }
    }
    mvprintw(y + 2, 14, "lead -> tail, %zu connections; a character: the largest force of its connections", nc);
    mvprintw(y + 3, 14, "of 2250 kN: .2%% :5%% -10%% =20%% +35%% *50%% #75%% @over; green <50%%, yellow <100%%, red over");
    return y + 4;
  }
  static int MinLines(int cols) { return kDeskLines + KeyMapHeight(cols); }
  // lines the key map takes at this width (its heading included)
  static int KeyMapHeight(int cols) {
    int x = 1, lines = 2;
    for (const KeyBinding& b : KeyMap()) {
      const int w = static_cast<int>(std::strlen(b.label)) + 5;
      if (x + w > cols) {
        ++lines;
        x = 1;
      }
      x += w;
    }
    return lines;
  }
  void KeyMapLines(int y, int cols) {
    attron(A_REVERSE);
    mvhline(y, 0, ' ', cols);
    mvprintw(y, 1, "KEYS%s", script_ ? " (script drive: the keyboard only pauses and quits)" : "");
    attroff(A_REVERSE);
    int x = 1, row = y + 1;
    for (const KeyBinding& b : KeyMap()) {
      const std::string item = std::string(1, b.key) + " " + b.label;
      if (x + static_cast<int>(item.size()) + 3 > cols) {
        ++row;
        x = 1;
      }
      attron(A_BOLD);
      mvaddch(row, x, static_cast<chtype>(b.key));
      attroff(A_BOLD);
      mvprintw(row, x + 1, " %s", b.label);
      x += static_cast<int>(item.size()) + 3;
    }
  }
  void DrawTooSmall(int rows, int cols) {
    const char* l1 = "haulsim drive: the terminal is too small";
    char l2[96], l3[96];
    std::snprintf(l2, sizeof l2, "it is %d x %d; the desk needs at least %d x %d (columns x lines)", cols, rows,
                  kMinColumns, MinLines(std::max(cols, kMinColumns)));
    std::snprintf(l3, sizeof l3, "the drive is paused: enlarge the window, or press q to quit");
    int y = std::max(0, rows / 2 - 1);
    for (const char* l : {static_cast<const char*>(l1), static_cast<const char*>(l2), static_cast<const char*>(l3)}) {
      if (y >= rows) break;
      mvaddnstr(y++, 0, l, cols);  // cut at the window edge, never wrapped
    }
  }

  const TrainModel& m_;
  std::string title_, speed_label_;
  bool script_;
};

// ---- files ---------------------------------------------------------------------------

std::string DefaultRecordName() { return io::UtcNow("drive-%Y%m%d-%H%M%S.csv"); }

// "dir/name.csv" -> "dir/name" + suffix
std::string Beside(const std::string& record, const std::string& suffix) {
  std::filesystem::path p(record);
  if (p.extension() == ".csv") p.replace_extension();
  return p.string() + suffix;
}

std::string LogCsv(const std::vector<LogRow>& log) {
  std::string s =
      "# haulsim drive log: one row per output sample (solver.output_interval_s), compared with the replay\n"
      "time_s,lead_front_position_m,lead_speed_mps,max_coupler_force_N,min_coupler_force_N,max_abs_acceleration_mps2\n";
  char buf[256];
  for (const LogRow& r : log) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", r.t_s, r.front_m, r.lead_speed_mps,
                  r.max_coupler_N, r.min_coupler_N, r.max_abs_accel_mps2);
    s += buf;
  }
  return s;
}

std::string Quote(const std::string& s) {
  if (s.find_first_of(" \t'\"$\\") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// RAII: the terminal is given back on every way out
struct CursesSession {
  SCREEN* screen = nullptr;
  ~CursesSession() {
    if (screen) {
      endwin();
      delscreen(screen);
    }
  }
};

// SIGINT, SIGTERM and SIGHUP end the drive like q (the record is written)
class DriveSignals {
 public:
  DriveSignals() {
    struct sigaction sa {};
    sa.sa_handler = OnDriveSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
    sigaction(SIGHUP, &sa, &old_hup_);
  }
  ~DriveSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
    sigaction(SIGHUP, &old_hup_, nullptr);
  }
  DriveSignals(const DriveSignals&) = delete;
  DriveSignals& operator=(const DriveSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {}, old_hup_ {};
};

}  // namespace

int DriveCommand(const DriveArgs& a) {
  // options
  double speed_up = 0.0;
  if (a.speed_up != "max") {
    char* end = nullptr;
    speed_up = std::strtod(a.speed_up.c_str(), &end);
    if (end == a.speed_up.c_str() || *end != '\0' || !(speed_up > 0.0) || speed_up > 1e6) {
      std::cerr << "error: --speed-up " << a.speed_up
                << ": must be a number of simulated seconds per wall second in (0, 1e6], or max (as fast as it goes)\n";
      return 2;
    }
  }
  const bool tty = isatty(STDIN_FILENO) && isatty(STDOUT_FILENO);
  if (!tty && a.script.empty()) {
    std::cerr << "error: drive needs a terminal: standard input and output must be a terminal (tty) for the "
                 "driver's desk; to drive without a screen, give the key presses with --script KEYS.txt\n";
    return 2;
  }
  const std::string kind = io::TomlFileKind(a.scenario);
  if (kind == "study" || kind == "calibration" || kind == "hdf5") {
    std::cerr << "error: " << a.scenario << " is a" << (kind == "hdf5" ? "n HDF5" : " " + kind)
              << " file; drive takes a scenario TOML file (as `haulsim run` does)\n";
    return 2;
  }
  io::Scenario sc;
  std::vector<ScriptKey> script;
  try {
    sc = io::LoadScenario(a.scenario, io::ScenarioOptions{a.overrides});
    if (!a.script.empty()) script = ReadKeyScript(a.script);
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const std::string record = a.record.empty() ? DefaultRecordName() : a.record;
  const std::filesystem::path out_dir = std::filesystem::absolute(record).parent_path();
  if (!std::filesystem::is_directory(out_dir)) {
    std::cerr << "error: --record " << record << ": output directory " << out_dir << " does not exist\n";
    return 4;
  }
  if (std::filesystem::is_directory(record)) {
    std::cerr << "error: --record " << record << " is a directory; give the control schedule CSV to write\n";
    return 2;
  }
  const std::string log_path = Beside(record, ".log.csv"), summary_path = Beside(record, ".summary.txt");

  TrainModel& model = sc.model;
  model.driving.mode = DrivingMode::kExternal;
  DriveSession session(model, speed_up, std::move(script));
  const std::string speed_label = speed_up > 0.0 ? "x" + std::string(a.speed_up) : "x max";

  DriveSignals signals;
  g_drive_signal = 0;
  TripResult result;
  std::exception_ptr failure;
  const auto wall0 = std::chrono::steady_clock::now();
  if (!tty) {
    // headless scripted drive: the same physics and pacing, no screen
    session.set_headless_progress(true);
    try {
      result = RunTrip(model, &session);
    } catch (...) {
      failure = std::current_exception();
    }
  } else {
    CursesSession curses;
    curses.screen = newterm(nullptr, stdout, stdin);
    if (!curses.screen) {
      const char* term = std::getenv("TERM");
      std::cerr << "error: drive cannot start the screen on this terminal (TERM=" << (term ? term : "(unset)")
                << "); set TERM, e.g. TERM=xterm-256color\n";
      return 2;
    }
    set_term(curses.screen);
    cbreak();
    noecho();
    keypad(stdscr, TRUE);
    curs_set(0);
    timeout(100);  // about 10 screens a second
    if (has_colors()) {
      start_color();
      use_default_colors();
      init_pair(kGreen, COLOR_GREEN, -1);
      init_pair(kYellow, COLOR_YELLOW, -1);
      init_pair(kRed, COLOR_RED, -1);
      init_pair(kHeading, COLOR_CYAN, -1);
    }
    Screen screen(model, sc.path, speed_label, !a.script.empty());
    // the first screen (and the size check) before the physics starts
    session.SetTooSmall(!screen.Draw(session.Snap(), false));
    std::atomic<bool> done{false};
    std::thread physics([&] {
      try {
        result = RunTrip(model, &session);
      } catch (...) {
        failure = std::current_exception();
      }
      done = true;
      session.Wake();
    });
    while (!done) {
      const int ch = getch();
      if (g_drive_signal) session.Wake();
      if (ch != ERR && ch != KEY_RESIZE && ch >= 0 && ch < 128) {
        const KeyBinding* b = FindKey(static_cast<char>(ch));
        if (!b) {
          session.Note("key '" + std::string(1, static_cast<char>(ch)) + "' is not in the key map (below)");
        } else if (!a.script.empty() && b->action != DeskAction::kPause && b->action != DeskAction::kQuit) {
          session.Note("a script drives: the keyboard only pauses (p) and quits (q)");
        } else {
          session.PushKey(b->action);
        }
      }
      session.SetTooSmall(!screen.Draw(session.Snap(), session.user_paused()));
    }
    physics.join();
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& e) {
      std::cerr << "error: drive: " << e.what() << "\n";
      return 3;
    }
  }
  if (result.status == TripStatus::kDiverged) {
    std::cerr << "error: " << sc.path << ": the trip failed: " << result.message << "\nno record written\n";
    return 3;
  }
  // why it ended, in the driver's words
  std::string ending = result.message;
  if (session.arrived()) ending = "arrived: the train stands within 2 km of the route end";
  else if (g_drive_signal) ending = std::string("interrupted by ") + (g_drive_signal == SIGTERM ? "SIGTERM" : g_drive_signal == SIGHUP ? "SIGHUP" : "SIGINT");
  else if (session.quit()) ending = "the driver quit";
  result.message = ending;

  // the replay command
  std::string replay = "haulsim run " + Quote(a.scenario);
  for (const std::string& o : a.overrides) replay += " --set " + Quote(o);
  if (!session.arrived() && result.status == TripStatus::kStopped) {
    // quit while the train may still move: the replay stops at the same instant (a
    // time limit on the control grid, which the steps land on anyway)
    char limit[64];
    std::snprintf(limit, sizeof limit, " --set solver.max_time_s=%.17g", result.summary.trip_time_s);
    replay += limit;
  }
  replay += " --set driving.mode=schedule --set driving.schedule_file=" +
            Quote(std::filesystem::absolute(record).lexically_normal().string()) + " -o " +
            Quote(Beside(record, ".trip.h5"));
  std::ostringstream summary;
  summary << "haulsim drive " << sc.path << "  layout: " << sc.layout << "\n";
  PrintTripSummary(summary, model, result, wall_s);
  char exact[512];
  std::snprintf(exact, sizeof exact,
                "  exact: trip_time_s %.17g  max_draft_force_N %.17g  max_buff_force_N %.17g  max_speed_mps %.17g  "
                "max_abs_acceleration_mps2 %.17g\n",
                result.summary.trip_time_s, result.summary.max_draft_force_N, result.summary.max_buff_force_N,
                result.summary.max_speed_mps, result.summary.max_abs_acceleration_mps2);
  summary << exact;
  summary << "record: " << record << " (" << result.controls.time_s.size() << " control changes)\n";
  summary << "log:    " << log_path << "\n";
  summary << "replay: " << replay << "\n";
  try {
    io::WriteScheduleCsv(record, result.controls, "haulsim drive");
    io::WriteTextFile(log_path, LogCsv(session.log()));
    io::WriteTextFile(summary_path, summary.str());
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  }
  std::cout << summary.str();
  return 0;
}

}  // namespace haulsim::app
