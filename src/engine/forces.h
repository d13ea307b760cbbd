// Vehicle forces other than the couplers (docs/model.md; [Wu2014] Sec. 3.1, and
// the Chinese traction-calculation practice behind its case study).
#pragma once

#include <string>

#include "engine/piecewise_linear.h"
#include "engine/units.h"

namespace haulsim {

// Davis-type basic (propulsion) resistance in N per kN of weight, v in km/h:
//   w0 = a + b v + c v^2
// Default: loaded rolling-bearing freight wagon of the Chinese traction-calculation
// rules, w0 = 0.92 + 0.0048 v + 0.000125 v^2.
struct DavisCoefficients {
  double a_N_per_kN = 0.92;
  double b_N_per_kN_per_kmh = 0.0048;
  double c_N_per_kN_per_kmh2 = 0.000125;
};

// Propulsion resistance magnitude (N) for a vehicle of weight m g at speed |v|.
double PropulsionResistance(const DavisCoefficients& d, double mass_kg, double speed_mps);
// Curving resistance magnitude (N): 600 / R N/kN of weight (R in m; R <= 0 is tangent).
double CurvingResistance(double mass_kg, double radius_m);
// Gravity component along the track (N, + pushing forward): -m g * grade, grade = dz/ds
// (small-angle form used by railway practice; consistent with potential m g z).
double GravityForce(double mass_kg, double grade);

// The same three forces inline, with the per-vehicle constants (DeriveResistance,
// built once per model) in one record. The operations are those of the functions
// above, so the results are bit-identical.
struct ResistanceConstants {
  double mass_kg = 0.0;
  double minus_weight_N = 0.0;  // -m g
  DavisCoefficients davis;
};
ResistanceConstants DeriveResistance(const DavisCoefficients& d, double mass_kg);
// Davis formula in N/kN with v in km/h (Chinese freight practice).
inline double PropulsionResistance(const ResistanceConstants& k, double speed_mps) {
  const double v = units::MpsToKmh(speed_mps < 0.0 ? -speed_mps : speed_mps);
  const DavisCoefficients& d = k.davis;
  const double w0 = d.a_N_per_kN + d.b_N_per_kN_per_kmh * v + d.c_N_per_kN_per_kmh2 * v * v;
  return units::NPerKnToRatio(w0) * k.mass_kg * units::kGravity_mps2;
}
// w_r = 600 / R N/kN (R in m; R <= 0 is tangent).
inline double CurvingResistance(const ResistanceConstants& k, double radius_m) {
  if (!(radius_m > 0.0)) return 0.0;
  return units::NPerKnToRatio(600.0 / radius_m) * k.mass_kg * units::kGravity_mps2;
}
// -m g * grade (small-angle form).
inline double GravityForce(const ResistanceConstants& k, double grade) { return k.minus_weight_N * grade; }

// Traction or dynamic-brake envelope at full notch: a constant force up to the speed
// where force x speed reaches the power limit, then constant power; or a table of
// force (N) against speed (m/s). Below `fade_speed_mps` the force fades linearly to
// zero (used for dynamic brake, whose force vanishes at standstill).
struct ForceEnvelope {
  double max_force_N = 0.0;
  double max_power_W = 0.0;        // <= 0 means no power limit
  double fade_speed_mps = 0.0;     // 0: no low-speed fade
  PiecewiseLinear table;           // if not empty, replaces the force/power form
};
double EnvelopeForce(const ForceEnvelope& e, double speed_mps);

// Locomotive traction capability.
struct LocomotiveParams {
  ForceEnvelope traction;
  ForceEnvelope dynamic_brake;
  double adhesion_coefficient = 0.40;  // caps |F| at adhesion * m g
  int notches = 0;                     // 0: continuous handle; else commands snap to k/notches
};

// Tractive force (N, >= 0) at handle fraction u in [0, 1] and speed |v|.
double TractiveForce(const LocomotiveParams& l, double mass_kg, double u, double speed_mps);
// Dynamic-brake force magnitude (N, >= 0) at handle fraction u in [0, 1].
double DynamicBrakeForce(const LocomotiveParams& l, double mass_kg, double u, double speed_mps);
// Snap a handle fraction to the locomotive's notches (identity when notches == 0).
double SnapToNotch(const LocomotiveParams& l, double u);

std::string ValidateEnvelope(const ForceEnvelope& e);

}  // namespace haulsim
