#include "engine/forces.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/units.h"

namespace haulsim {

double PropulsionResistance(const DavisCoefficients& d, double mass_kg, double speed_mps) {
  // Davis formula in N/kN with v in km/h (Chinese freight practice).
  const double v = units::MpsToKmh(std::abs(speed_mps));
  const double w0 = d.a_N_per_kN + d.b_N_per_kN_per_kmh * v + d.c_N_per_kN_per_kmh2 * v * v;
  return units::NPerKnToRatio(w0) * mass_kg * units::kGravity_mps2;
}

double CurvingResistance(double mass_kg, double radius_m) {
  // w_r = 600 / R N/kN (R in m).
  if (!(radius_m > 0.0)) return 0.0;
  return units::NPerKnToRatio(600.0 / radius_m) * mass_kg * units::kGravity_mps2;
}

double GravityForce(double mass_kg, double grade) { return -mass_kg * units::kGravity_mps2 * grade; }

ResistanceConstants DeriveResistance(const DavisCoefficients& d, double mass_kg) {
  ResistanceConstants k;
  k.mass_kg = mass_kg;
  k.minus_weight_N = -mass_kg * units::kGravity_mps2;  // as in GravityForce
  k.davis = d;
  return k;
}

double EnvelopeForce(const ForceEnvelope& e, double speed_mps) {
  const double v = std::abs(speed_mps);
  double F;
  if (!e.table.empty()) {
    F = e.table(v);
  } else {
    F = e.max_force_N;
    if (e.max_power_W > 0.0 && v * F > e.max_power_W) F = e.max_power_W / v;
  }
  if (e.fade_speed_mps > 0.0 && v < e.fade_speed_mps) F *= v / e.fade_speed_mps;
  return std::max(F, 0.0);
}

double SnapToNotch(const LocomotiveParams& l, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (l.notches <= 0) return u;
  return std::round(u * l.notches) / l.notches;
}

double TractiveForce(const LocomotiveParams& l, double mass_kg, double u, double speed_mps) {
  // Notch-scaled envelope, capped by adhesion.
  const double F = SnapToNotch(l, u) * EnvelopeForce(l.traction, speed_mps);
  return std::min(F, l.adhesion_coefficient * mass_kg * units::kGravity_mps2);
}

double DynamicBrakeForce(const LocomotiveParams& l, double mass_kg, double u, double speed_mps) {
  const double F = SnapToNotch(l, u) * EnvelopeForce(l.dynamic_brake, speed_mps);
  return std::min(F, l.adhesion_coefficient * mass_kg * units::kGravity_mps2);
}

std::string ValidateEnvelope(const ForceEnvelope& e) {
  std::ostringstream os;
  if (!e.table.empty()) {
    const std::string t = e.table.Validate();
    if (!t.empty()) return "table: " + t;
    for (double y : e.table.y())
      if (y < 0.0) return "table forces must be >= 0";
    if (e.table.x().front() < 0.0) return "table speeds must be >= 0";
    return {};
  }
  if (!(e.max_force_N >= 0.0)) os << "max_force = " << e.max_force_N << " (allowed: >= 0)";
  if (!(e.max_power_W >= 0.0)) os << "max_power = " << e.max_power_W << " (allowed: >= 0)";
  if (!(e.fade_speed_mps >= 0.0)) os << "fade_speed = " << e.fade_speed_mps << " (allowed: >= 0)";
  return os.str();
}

}  // namespace haulsim
