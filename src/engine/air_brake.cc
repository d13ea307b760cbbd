#include "engine/air_brake.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/exp.h"
#include "engine/units.h"

namespace haulsim {

void SetSourceDelays(AirBrakeParams& p) {
  for (BrakeSource& s : p.sources) {
    if (s.kind == SourceKind::kRemote) s.delay_s = p.dp_delay_s;
    if (s.kind == SourceKind::kEndOfTrain) s.delay_s = p.eot_delay_s;
  }
}

AirBrakeCurves::AirBrakeCurves() {
  // Plausible Chinese 120-valve figures for a 600 kPa brake pipe (docs/air_brake.md).
  propagation_speed = PiecewiseLinear({50e3, 170e3}, {170.0, 190.0});
  max_pressure = PiecewiseLinear({50e3, 100e3, 140e3, 170e3}, {110e3, 240e3, 340e3, 420e3});
  charging_rate = PiecewiseLinear({50e3, 170e3}, {0.08, 0.15});
}

namespace {

// The emergency phase's pressure at the end of its first stage (PhasePressure).
double EmergencyFirstStageEnd(const AirBrakeCurves& c, const BrakePhase& ph) {
  const double p1 = std::max(ph.p0, c.emergency_first_stage_Pa);
  const double t1 = c.emergency_first_stage_time_s;
  return std::min(p1 + (ph.p0 - p1) * Exp(-c.emergency_first_stage_rate_per_s * t1), ph.target);
}

}  // namespace

double PhasePressure(const AirBrakeCurves& c, const BrakePhase& ph, double t) {
  const double tau = std::max(0.0, t - ph.t0);
  if (ph.emergency) {
    // fast first stage, then the slower rise (emergency form of Eq. (6))
    const double p1 = std::max(ph.p0, c.emergency_first_stage_Pa);
    const double t1 = c.emergency_first_stage_time_s;
    const double r1 = c.emergency_first_stage_rate_per_s;
    if (tau <= t1) return std::min(p1 + (ph.p0 - p1) * Exp(-r1 * tau), ph.target);
    const double p_t1 = ph.has_first_stage_end ? ph.first_stage_end_Pa : EmergencyFirstStageEnd(c, ph);
    return ph.target + (p_t1 - ph.target) * Exp(-ph.beta * (tau - t1));
  }
  // Eq. (6) from p0 (application) or the exponential fall (release), clamped to the
  // interval between p0 and the target. A release falls towards a point below zero
  // (kReleaseVentOffset_Pa) so that the cylinder is empty after a finite time.
  const double goal = ph.target == 0.0 && ph.p0 > 0.0 ? -kReleaseVentOffset_Pa : ph.target;
  const double p = goal + (ph.p0 - goal) * Exp(-ph.beta * tau);
  return std::clamp(p, std::min(ph.p0, ph.target), std::max(ph.p0, ph.target));
}

std::vector<double> BrakePipePositions(const std::vector<double>& length_m) {
  std::vector<double> s(length_m.size());
  double front = 0.0;
  for (std::size_t i = 0; i < length_m.size(); ++i) {
    s[i] = front + 0.5 * length_m[i];
    front += length_m[i];
  }
  return s;
}

double SignalDelay(const std::vector<BrakeSource>& sources, const std::vector<double>& s, std::size_t i,
                   double v_air, int* k_nearest) {
  // Eq. (3) of [Wu2014]: the earliest arrival over every signal source
  double t = std::numeric_limits<double>::infinity();
  int k = std::numeric_limits<int>::max();
  for (const BrakeSource& src : sources) {
    const std::size_t j = static_cast<std::size_t>(src.vehicle);
    t = std::min(t, src.delay_s + std::abs(s[i] - s[j]) / v_air);
    k = std::min(k, std::abs(static_cast<int>(i) - src.vehicle));
  }
  if (k_nearest) *k_nearest = k;
  return t;
}

namespace {

void AddPhase(const AirBrakeCurves& c, CylinderState& cyl, const BrakePhase& ph_in, double now) {
  BrakePhase ph = ph_in;
  // a phase starting after the new one never happens: the new wave supersedes it
  while (cyl.count > 0 && cyl.phases[cyl.count - 1].t0 >= ph.t0) --cyl.count;
  ph.p0 = CylinderPressure(c, cyl, ph.t0);
  if (ph.emergency) {  // once for the phase, not at every evaluation
    ph.first_stage_end_Pa = EmergencyFirstStageEnd(c, ph);
    ph.has_first_stage_end = true;
  }
  // drop phases wholly in the past (keep the one in force now)
  while (cyl.count >= 2 && cyl.phases[1].t0 <= now) {
    for (int i = 1; i < cyl.count; ++i) cyl.phases[i - 1] = cyl.phases[i];
    --cyl.count;
  }
  if (cyl.count == CylinderState::kMaxPhases) {
    for (int i = 1; i < cyl.count; ++i) cyl.phases[i - 1] = cyl.phases[i];
    --cyl.count;
  }
  cyl.phases[cyl.count++] = ph;
}

}  // namespace

void ApplyBrakeCommand(const AirBrakeParams& p, const std::vector<double>& s_m, const BrakeCommand& cmd, double t,
                       AirBrakeState& st) {
  const AirBrakeCurves& c = p.curves;
  const std::size_t n = s_m.size();
  if (st.cylinders.size() != n) st.cylinders.assign(n, CylinderState{});
  if (st.independent.size() != n) st.independent.assign(n, BrakePhase{});
  const BrakeCommand before = st.command;
  st.command = cmd;
  st.command_time_s = t;

  // independent brake: no propagation, a first-order change towards the handle target
  if (cmd.independent != before.independent) {
    st.idle = false;
    for (std::size_t i = 0; i < n; ++i) {
      BrakePhase& ph = st.independent[i];
      const double p_now = PhasePressure(c, ph, t);
      ph = BrakePhase{t, p_now, cmd.independent * c.independent_max_pressure_Pa, c.independent_rate_per_s, false};
    }
  }

  // automatic brake: what kind of wave is this? (120 valves release directly: a
  // smaller reduction does nothing; after an emergency only a full release acts)
  enum { kNone, kService, kEmergency, kRelease } kind = kNone;
  const bool released = !cmd.emergency && cmd.reduction_Pa == 0.0;
  if (cmd.emergency && !st.in_emergency) {
    kind = kEmergency;
    st.in_emergency = true;
  } else if (released && (st.in_emergency || st.applied_reduction_Pa > 0.0)) {
    kind = kRelease;
    st.in_emergency = false;
    st.applied_reduction_Pa = 0.0;
  } else if (!st.in_emergency && !cmd.emergency && cmd.reduction_Pa > st.applied_reduction_Pa) {
    kind = kService;  // a first or a further (graduated) reduction
    st.applied_reduction_Pa = cmd.reduction_Pa;
  }
  st.last_wave_applied = kind == kService || kind == kEmergency;
  if (kind == kNone) return;
  st.idle = false;

  const double gamma = p.sources.size() > 1 ? c.dp_gamma : 1.0;
  double v_air, target, b0;
  if (kind == kEmergency) {
    v_air = c.emergency_propagation_speed_mps;
    target = c.emergency_max_pressure_Pa;
    b0 = c.emergency_rate_per_s;
  } else if (kind == kService) {
    v_air = c.f1_scale * c.propagation_speed(cmd.reduction_Pa);  // Eq. (2)
    target = c.f2_scale * c.max_pressure(cmd.reduction_Pa);      // Eq. (4)
    b0 = c.f3_scale * c.charging_rate(cmd.reduction_Pa);
  } else {
    v_air = c.release_propagation_speed_mps;
    target = 0.0;
    b0 = c.release_rate_per_s;
  }
  for (std::size_t i = 0; i < n; ++i) {
    CylinderState& cyl = st.cylinders[i];
    int k = 0;
    const double delay = SignalDelay(p.sources, s_m, i, v_air, &k);  // Eq. (3)
    const double beta = b0 / (1.0 + c.charging_distance_factor * k) * gamma;  // Eq. (5)
    cyl.delay_s = delay;
    cyl.beta = beta;
    cyl.k = k;
    AddPhase(c, cyl, BrakePhase{t + delay, 0.0, target, beta, kind == kEmergency}, t);
  }
}

double BrakeForce(const BrakeRigging& r, double p_Pa, double speed_mps) {
  if (!(p_Pa > 0.0)) return 0.0;
  // total shoe force, then the empirical shoe friction mu(v, K)
  const double shoe_total_N = p_Pa * r.piston_area_m2 * r.rigging_ratio * r.efficiency;
  const double K = units::NToKn(shoe_total_N) / r.shoes;
  const double v = units::MpsToKmh(std::abs(speed_mps));
  const ShoeFriction& f = r.friction;
  const double mu = f.a * (f.p * K + f.b) / (f.c * K + f.b) * (v + f.d) / (f.e * v + f.d);
  return shoe_total_N * mu;
}

std::string ValidateAirBrake(const AirBrakeParams& p, std::size_t n_vehicles) {
  const AirBrakeCurves& c = p.curves;
  std::ostringstream os;
  auto table = [&](const char* name, const PiecewiseLinear& t, bool positive) -> bool {
    const std::string e = t.Validate();
    if (!e.empty()) {
      os << name << ": " << e;
      return false;
    }
    if (!t.IsMonotoneNonDecreasing()) {
      os << name << ": values must not decrease with the reduction (a non-monotone curve)";
      return false;
    }
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (positive && !(t.y()[i] > 0.0)) {
        os << name << ": value " << t.y()[i] << " at point " << i + 1 << " (allowed: > 0)";
        return false;
      }
      if (t.x()[i] < 0.0 || t.x()[i] > c.brake_pipe_pressure_Pa) {
        os << name << ": reduction " << t.x()[i] / 1000 << " kPa at point " << i + 1 << " (allowed: [0, "
           << c.brake_pipe_pressure_Pa / 1000 << "] kPa, the brake-pipe pressure)";
        return false;
      }
    }
    return true;
  };
  if (!(c.brake_pipe_pressure_Pa > 0.0)) return "brake_pipe_pressure must be > 0";
  if (!(c.min_service_reduction_Pa > 0.0 && c.min_service_reduction_Pa <= c.full_service_reduction_Pa &&
        c.full_service_reduction_Pa <= c.brake_pipe_pressure_Pa))
    return "reductions must satisfy 0 < min_service <= full_service <= brake_pipe_pressure";
  if (!table("f1 (propagation speed)", c.propagation_speed, true)) return os.str();
  if (!table("f2 (maximum cylinder pressure)", c.max_pressure, true)) return os.str();
  if (!table("f3 (charging rate)", c.charging_rate, true)) return os.str();
  auto pos = [&](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) os << name << " = " << v << " (allowed: > 0)";
    return os.tellp() == 0;
  };
  if (!pos("emergency_propagation_speed", c.emergency_propagation_speed_mps) ||
      !pos("release_propagation_speed", c.release_propagation_speed_mps) ||
      !pos("emergency_max_pressure", c.emergency_max_pressure_Pa) ||
      !pos("emergency_first_stage_rate", c.emergency_first_stage_rate_per_s) ||
      !pos("emergency_rate", c.emergency_rate_per_s) || !pos("release_rate", c.release_rate_per_s) ||
      !pos("independent_rate", c.independent_rate_per_s) || !pos("dp_gamma", c.dp_gamma) ||
      !pos("f1_scale", c.f1_scale) || !pos("f2_scale", c.f2_scale) || !pos("f3_scale", c.f3_scale))
    return os.str();
  if (!(c.charging_distance_factor >= 0.0)) return "charging_distance_factor must be >= 0";
  if (p.sources.empty()) return "at least one signal source (the lead) is needed";
  for (std::size_t j = 0; j < p.sources.size(); ++j) {
    const BrakeSource& s = p.sources[j];
    if (s.vehicle < 0 || static_cast<std::size_t>(s.vehicle) >= n_vehicles) {
      os << "source " << j + 1 << ": vehicle " << s.vehicle << " is outside the consist (allowed: 0 to "
         << n_vehicles - 1 << ", counted from the lead)";
      return os.str();
    }
    if (!(s.delay_s >= 0.0)) {
      os << "source " << j + 1 << ": delay " << s.delay_s << " s (allowed: >= 0)";
      return os.str();
    }
  }
  return {};
}

std::string ValidateBrakeCommand(const AirBrakeCurves& c, const BrakeCommand& cmd) {
  std::ostringstream os;
  if (!(cmd.reduction_Pa >= 0.0 && cmd.reduction_Pa <= c.brake_pipe_pressure_Pa)) {
    os << "brake-pipe reduction " << cmd.reduction_Pa / 1000 << " kPa (allowed: 0, or ["
       << c.min_service_reduction_Pa / 1000 << ", " << c.brake_pipe_pressure_Pa / 1000
       << "] kPa; it cannot exceed the brake-pipe pressure)";
  } else if (cmd.reduction_Pa > 0.0 && cmd.reduction_Pa < c.min_service_reduction_Pa) {
    os << "brake-pipe reduction " << cmd.reduction_Pa / 1000 << " kPa is below the minimum service reduction "
       << c.min_service_reduction_Pa / 1000 << " kPa (allowed: 0, or [" << c.min_service_reduction_Pa / 1000 << ", "
       << c.brake_pipe_pressure_Pa / 1000 << "] kPa)";
  } else if (!(cmd.independent >= 0.0 && cmd.independent <= 1.0)) {
    os << "independent brake " << cmd.independent << " (allowed: [0, 1])";
  }
  return os.str();
}

}  // namespace haulsim
