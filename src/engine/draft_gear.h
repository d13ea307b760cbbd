// Wagon connection element: two friction draft gears in series plus coupler slack,
// modelled as one force element between adjacent vehicles (Sec. 3.2 of [Wu2014]).
//
// Sign convention (docs/model.md): deflection delta > 0 in draft (extension),
// force F > 0 in tension. Each side (draft, buff) has its own characteristic.
//
// Two models:
//  * wedge-spring, Eq. (1) of [Wu2014] after Cole [9]:
//        F_c = F_s(x) tan(theta) / (tan(theta) + mu(v))
//    with the friction term signed so that loading (|x| increasing) uses
//    tan(theta) - mu (force above the spring) and unloading tan(theta) + mu.
//    F_s(x) is zero inside the slack, ramps to the preload over a short engagement
//    travel, follows a power-law spring over the gear travel, and adds a limiting
//    stiffness once the gears are solid (the solid part carries no wedge friction).
//  * look-up table: measured loading and unloading F-x curves per side.
// Both switch between loading and unloading through a velocity band of width v0:
//  * improved smoothing (Fig. 4 of [Wu2014], after Qi et al. [10]): the band is
//    [-v0, 0] on the unloading side, so loading always sees full friction;
//  * traditional smoothing: the band is [-v0, v0] around zero.
// Within the band w follows one of two shapes:
//  * linear (Fig. 4 of [Wu2014]): a straight line, with corners at both ends of the
//    band where dw/dq jumps between 0 and its slope;
//  * cubic: the smoothstep -1 + 2 t^2 (3 - 2 t) of t = (q - q_lo) / (q_hi - q_lo),
//    the same band and end values with dw/dq continuous (zero at both ends). Not of
//    [Wu2014]: an option that takes the corners out of the force, which a
//    second-order integrator otherwise resolves with short steps
//    (docs/performance.md, item 17).
//
// Validated (tests/engine/draft_gear_test.cc): hysteresis loop areas are >= 0,
// loading >= unloading at equal deflection, the stored-energy function is the
// integral of the spring force, and the analytic Jacobian matches finite differences.
#pragma once

#include <cstddef>
#include <string>

#include "engine/piecewise_linear.h"

namespace haulsim {

enum class DraftGearModel { kWedgeSpring, kLookupTable };
enum class Smoothing { kImproved, kTraditional };
enum class SmoothingShape { kLinear, kCubic };

// One side (draft or buff) of a connection. All SI.
struct GearSide {
  double slack_m = 0.0049;            // free travel on this side before the gears engage
  double preload_N = 200e3;           // spring force at engagement (preload)
  double engagement_m = 0.002;        // travel over which the preload step is smoothed
  double travel_m = 0.166;            // gear travel of the connection (two gears in series)
  double spring_force_full_N = 934e3; // spring force F_s at full travel
  double spring_exponent = 2.0;       // F_s = F_pre + (F_full - F_pre) (u/travel)^n
  double limiting_stiffness_N_per_m = 1.0e8;  // once solid (coupler + car body)
  double tan_wedge_angle = 0.5773502691896257;  // tan(theta), theta = 30 deg (Eq. (1) uses only tan)
  // Stribeck-like friction mu(v) = mu_k + (mu_s - mu_k) exp(-|v| / v_s).
  double mu_static = 0.36;
  double mu_kinetic = 0.34;
  double stribeck_velocity_mps = 0.05;
  // Look-up table model: force magnitudes against deflection measured from the
  // end of the slack (u >= 0). The unloading curve must lie at or below loading.
  PiecewiseLinear loading_table;
  PiecewiseLinear unloading_table;
};

struct DraftGearParams {
  DraftGearModel model = DraftGearModel::kWedgeSpring;
  Smoothing smoothing = Smoothing::kImproved;
  SmoothingShape smoothing_shape = SmoothingShape::kLinear;
  double smoothing_velocity_mps = 0.01;  // v0
  // Total free slack of the connection and the share of it on the draft side; the
  // sides' slack_m follow from these (SplitSlack).
  double slack_m = 0.0098;
  double slack_draft_fraction = 0.5;
  GearSide draft;
  GearSide buff;
};

// Sets draft.slack_m and buff.slack_m from slack_m and slack_draft_fraction.
void SplitSlack(DraftGearParams& p);

// Force and its partial derivatives for one connection.
struct ConnectionForce {
  double F_N = 0.0;           // coupler force, + in tension
  double dF_ddelta = 0.0;     // N/m  (>= 0 by construction)
  double dF_dvelocity = 0.0;  // N s/m (may be negative through the Stribeck decay)
};

// Constants of one side of a connection derived from its GearSide (DeriveConnection):
// what the wedge-spring force evaluation reads, with the differences it needs
// precomputed, in one compact record (the GearSide itself also carries the tables).
// The evaluation does the same floating-point operations as with the GearSide, so
// its results are bit-identical.
struct SideConstants {
  double slack_m = 0.0;
  double engagement_m = 0.0;
  double travel_m = 0.0;                 // T
  double preload_N = 0.0;
  double ramp_slope_N_per_m = 0.0;       // preload / engagement
  double span_N = 0.0;                   // F_full - F_pre
  double spring_travel_m = 0.0;          // T - engagement
  double spring_exponent = 2.0;          // n
  double spring_exponent_m1 = 1.0;       // n - 1
  int exponent_kind = 0;                 // n == 1 or 2 (r^(n-1) exact without pow); 0: any n
  double spring_force_full_N = 0.0;
  double limiting_stiffness_N_per_m = 0.0;
  double tan_wedge_angle = 0.0;
  double mu_kinetic = 0.0;
  double mu_drop = 0.0;                  // mu_s - mu_k
  double stribeck_velocity_mps = 0.0;    // v_s
  // for the step's error control (GearRegion, StiffnessBound)
  double table_end_m = 0.0;              // look-up table: travel where the shorter table ends
  double engagement_bound_N_per_m = 0.0; // StiffnessBound halfway up the engagement
};

struct ConnectionConstants {
  SideConstants draft, buff;
  DraftGearModel model = DraftGearModel::kWedgeSpring;
  Smoothing smoothing = Smoothing::kImproved;
  SmoothingShape smoothing_shape = SmoothingShape::kLinear;
  double smoothing_velocity_mps = 0.01;  // v0
};

SideConstants DeriveSide(const GearSide& s);
ConnectionConstants DeriveConnection(const DraftGearParams& p);

// Spring force magnitude F_s (without friction, without the solid part) at a
// deflection magnitude d >= 0 measured from the neutral position; and its slope.
double SpringForce(const GearSide& s, double d_m, double* slope = nullptr);
// Force of the solid (limiting-stiffness) part.
double SolidForce(const GearSide& s, double d_m, double* slope = nullptr);
// Elastic energy stored at deflection magnitude d: integral of the spring and solid
// forces (wedge-spring), or of the unloading curve (look-up table).
double StoredEnergy(const DraftGearParams& p, double delta_m);
// Friction coefficient mu(|v|).
double FrictionCoefficient(const GearSide& s, double speed_mps, double* slope = nullptr);
// Branch weight w in [-1, 1]: +1 fully loading, -1 fully unloading, as a function of
// q = d|delta|/dt (the loading velocity), the smoothing approach and the shape of w
// within the band; dw/dq in *slope.
double BranchWeight(Smoothing smoothing, double v0, double q_mps, double* slope = nullptr,
                    SmoothingShape shape = SmoothingShape::kLinear);

// Region of the characteristic that deflection delta lies in, signed by the side
// (+ draft, - buff): 0 inside the slack, 1 on the preload ramp, 2 on the spring (or
// the table), 3 solid. The force is smooth within a region; at the boundaries its
// slope jumps. On the derived constants (DeriveConnection), inline: the step's error
// control asks it of every connection.
inline int GearRegion(const ConnectionConstants& c, double delta_m) {
  const bool draft = delta_m >= 0.0;
  const SideConstants& s = draft ? c.draft : c.buff;
  const int sign = draft ? 1 : -1;
  const double u = (draft ? delta_m : -delta_m) - s.slack_m;
  if (u <= 0.0) return 0;
  if (c.model == DraftGearModel::kLookupTable) return sign * (u > s.table_end_m ? 3 : 2);
  if (u < s.engagement_m) return sign;
  return sign * (u < s.travel_m ? 2 : 3);
}
// Largest slope dF/d(delta) of the connection at deflection delta over every branch
// (loading to unloading): for the wedge-spring model the spring slope times the
// loading factor tan(theta) / (tan(theta) - mu_max), plus the solid stiffness.
double StiffnessBound(const DraftGearParams& p, double delta_m);

// Eq. (1) of [Wu2014] (or the table model): force of a connection at deflection
// delta and deflection rate delta_dot, with partial derivatives.
ConnectionForce EvaluateConnection(const DraftGearParams& p, double delta_m, double delta_dot_mps);

// The same with the derived constants c = DeriveConnection(p) (p is read only by the
// look-up-table model).
ConnectionForce EvaluateConnection(const ConnectionConstants& c, const DraftGearParams& p, double delta_m,
                                   double delta_dot_mps);

// Every connection of a train at once: c, p, delta, delta_dot hold nc entries;
// writes F (N) and, when dF_ddelta / dF_dvelocity are not null, the partial
// derivatives (unclamped).
void EvaluateConnections(const ConnectionConstants* c, const DraftGearParams* p, std::size_t nc,
                         const double* delta_m, const double* delta_dot_mps, double* F_N, double* dF_ddelta,
                         double* dF_dvelocity);

// Returns "" when the parameters are usable, otherwise what is wrong (names the field).
std::string ValidateDraftGear(const DraftGearParams& p);

}  // namespace haulsim
