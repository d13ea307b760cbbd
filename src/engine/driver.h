// Automatic driver: follows the route's speed limits with traction and dynamic brake,
// and uses the air brake only where the dynamic brake at full cannot hold the train,
// and for the final stop.
//
// At the start of a trip it plans the speeds (PlanSpeeds): backwards from the route
// end, the lowest limit under the whole train less a margin, and the braking curves
// to every lower limit, dv^2/ds = 2 a(s, v) with a the deceleration the dynamic brake
// alone gives there (a fraction of its force, the resistance and the mean grade
// under the train), at most the planning deceleration b. A descent ahead of a
// lower limit thus starts the braking early enough for the dynamic brake alone.
// At every control interval it
//  1. reads the target from the plan at the lead's front (and the braking curve
//     v = sqrt(2 b d) to a stop at the route end);
//  2. computes a handle demand u* in [-1, 1] (+ traction, - dynamic brake): a
//     feed-forward of the train's gravity and resistance divided by the capability
//     at the current speed (braking for the grade anticipation_s ahead where that
//     needs more), plus proportional-integral action on the speed error;
//  3. moves the handle towards u* no faster than `handle_rate_per_s`, dwelling at
//     idle for `coast_time_s` when switching between power and brake.
//  4. uses the air brake when dynamic brake alone cannot hold the target: with the
//     dynamic brake handle at full and the speed above target + apply_overspeed, it makes
//     a minimum service reduction; every graduate_interval it reduces further while
//     still too fast (up to full service); it releases once the speed is
//     release_underspeed below target and the application has lasted min_hold_s; it
//     does not re-apply within recharge_time_s of a release (the auxiliary
//     reservoirs recharge). No traction while the air brake is applied, nor for
//     release_traction_delay_s after a release (the cylinders are still venting).
//  5. stops at the end of the route with a minimum service application (as in the
//     paper's case study) once the remaining distance calls for it at
//     stop_deceleration_mps2.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/controls.h"

namespace haulsim {

struct TrainModel;

// The planned speed along the route (front position of the lead), on a grid.
struct BrakingPlan {
  double s0_m = 0.0, ds_m = 10.0;
  std::vector<double> v_mps;  // at s0 + k ds
  double inertia_kg = 0.0;    // the train's inertia (the plan's feed-forward)
  double At(double s_m) const;  // linear between grid points
};

// Plans the speeds of the automatic driver over the whole route (see above).
BrakingPlan PlanSpeeds(const TrainModel& m);

struct DriverState {
  BrakingPlan plan;             // made at the first control update
  double handle = 0.0;          // current handle, [-1, 1]
  double integral = 0.0;        // integral of speed error (m)
  double idle_since_s = 0.0;    // time the handle last reached idle
  double target_mps = 0.0;      // last target speed (for records)
  double next_action_s = 0.0;   // next control update
  std::int64_t db_saturated_steps = 0;  // control updates with DB saturated and speed above target
  bool stopping = false;        // final stop in progress
  double reduction_Pa = 0.0;    // air brake: reduction applied (0: released)
  double brake_changed_s = -1e9;  // time of the last application or graduation
  double applied_s = -1e9;        // time of the first reduction of this application
  double released_s = -1e9;       // time of the last release
  bool final_stop_brake = false;  // the final minimum-service stop has been made
};

// Computes the next controls from the train state (x, v of every vehicle).
Controls AutoDrive(const TrainModel& m, const double* x, const double* v, double t_s, DriverState& d);

// Target speed for the lead at front position s_front: the plan, and the braking
// curve to the stop at the route end.
double TargetSpeed(const TrainModel& m, const BrakingPlan& plan, double s_front_m);

}  // namespace haulsim
