// Air brake, the fitted model of Eqs. (2) to (6) of [Wu2014] (Sec. 3.3), with
// distributed-power and end-of-train signal sources, service (graduated), emergency
// (two-stage) and release, and the locomotive independent brake.
//
// The driver's brake valve sets a brake-pipe reduction P_r. A change of command is a
// wave that starts at every signal source j (the lead, each remote DP locomotive with
// its communication delay t_dLj, an optional end-of-train device) and reaches vehicle
// i after
//     t_di = min_j ( t_dLj + |s_i - s_Lj| / v_air ),   v_air = f1(P_r)        Eqs. (2), (3)
// From then its cylinder pressure moves towards the command's target with the
// charging parameter beta_i:
//     P_max = f2(P_r)                                                            Eq. (4)
//     beta_i = f3(P_r, k_i) gamma_i,  f3 = b0(P_r) / (1 + b1 k_i)                Eq. (5)
//     P_i(t) = P_max (1 - exp(-beta_i (t - t_di))),  0 <= P_i <= P_max          Eq. (6)
// (from a non-zero pressure, P_i(t) = P_max + (P_0 - P_max) exp(-beta_i (t - t_di)),
// which is Eq. (6) when P_0 = 0). k_i is the distance in vehicles to the nearest
// source; gamma_i = dp_gamma for trains with more than one source, else 1.
// Emergency: a fast first stage to emergency_first_stage (about 130 kPa for the
// Chinese 120 valve) at rate emergency_first_stage_rate, then from
// emergency_first_stage_time after arrival a slower rise to the emergency maximum.
// Release: a release wave (its own speed) and an exponential fall, rate b_rel/(1+b1 k).
// Independent brake (locomotives only): no delay, first-order rise or fall.
//
// Brake force: P x piston area x rigging ratio x rigging efficiency x friction
// mu_shoe(v, K), with the shoe force K = P A ratio eff / shoes, from the Chinese
// empirical shoe-friction form mu = a (p K + b)/(c K + b) (v + d)/(e v + d)
// (K in kN, v in km/h): high-friction composite a,p,b,c,d,e = 0.41,1,200,4,150,2;
// medium-phosphorus cast iron 0.64,3.6,100,14,100,5.
//
// Validated (tests/engine/air_brake_test.cc): delays follow Eq. (3), pressures rise
// monotonically and never exceed P_max, emergency outpaces full service, extra
// sources never lengthen a delay, release returns every cylinder to zero.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/brake_phase.h"
#include "engine/piecewise_linear.h"

namespace haulsim {

// The driver's brake-valve command (part of Controls).
struct BrakeCommand {
  double reduction_Pa = 0.0;  // brake-pipe reduction P_r; 0 = release / running
  bool emergency = false;
  double independent = 0.0;   // locomotive independent brake handle, [0, 1]
  bool operator==(const BrakeCommand&) const = default;
};

struct AirBrakeCurves {
  double brake_pipe_pressure_Pa = 600e3;
  double min_service_reduction_Pa = 50e3;
  double full_service_reduction_Pa = 170e3;
  PiecewiseLinear propagation_speed;   // f1: P_r (Pa) -> v_air (m/s), service
  PiecewiseLinear max_pressure;        // f2: P_r (Pa) -> P_max (Pa)
  PiecewiseLinear charging_rate;       // b0 of f3: P_r (Pa) -> 1/s
  double charging_distance_factor = 0.004;  // b1 of f3, per vehicle
  double dp_gamma = 1.0;                    // gamma_i for multi-source trains
  double emergency_propagation_speed_mps = 250.0;
  double emergency_max_pressure_Pa = 450e3;
  double emergency_first_stage_Pa = 130e3;
  double emergency_first_stage_rate_per_s = 4.0;
  double emergency_first_stage_time_s = 1.5;
  double emergency_rate_per_s = 0.20;
  double release_propagation_speed_mps = 180.0;
  double release_rate_per_s = 0.12;
  double independent_max_pressure_Pa = 300e3;
  double independent_rate_per_s = 0.5;
  // factors on f1, f2 and f3 (so sweeps and calibration can move whole curves)
  double f1_scale = 1.0, f2_scale = 1.0, f3_scale = 1.0;
  AirBrakeCurves();  // plausible 120-valve defaults (see docs/air_brake.md)
};

// Where a brake-pipe signal starts: the lead, a remote DP locomotive, an end-of-train
// device, or a source listed by hand.
enum class SourceKind : std::uint8_t { kLead, kRemote, kEndOfTrain, kListed };

struct BrakeSource {
  int vehicle = 0;        // counted from the lead (0)
  double delay_s = 0.0;   // communication delay t_dL
  SourceKind kind = SourceKind::kLead;
};

struct ShoeFriction {
  // mu = a (p K + b) / (c K + b) * (v + d) / (e v + d), K in kN per shoe, v in km/h
  double a = 0.41, p = 1.0, b = 200.0, c = 4.0, d = 150.0, e = 2.0;
  static ShoeFriction Composite() { return ShoeFriction{}; }
  static ShoeFriction CastIron() { return ShoeFriction{0.64, 3.6, 100.0, 14.0, 100.0, 5.0}; }
};

struct BrakeRigging {
  double piston_area_m2 = 0.0507;  // 254 mm cylinder
  double rigging_ratio = 8.0;
  double efficiency = 0.9;
  int shoes = 8;
  ShoeFriction friction;
};

struct AirBrakeParams {
  bool enabled = true;
  AirBrakeCurves curves;
  std::vector<BrakeSource> sources{BrakeSource{}};  // lead only by default
  // the delays of the remote and end-of-train sources (what SetSourceDelays applies)
  double dp_delay_s = 1.0;
  double eot_delay_s = 1.5;
};

// Sets the delay of every remote source to dp_delay_s and of every end-of-train
// source to eot_delay_s.
void SetSourceDelays(AirBrakeParams& p);

// A release decays towards -5 kPa and is clamped at 0, so cylinders empty completely.
inline constexpr double kReleaseVentOffset_Pa = 5e3;

struct AirBrakeState {
  std::vector<CylinderState> cylinders;   // per vehicle, automatic brake
  std::vector<BrakePhase> independent;    // per vehicle (locomotives use it)
  BrakeCommand command;                   // last command applied
  double command_time_s = -1.0;
  double applied_reduction_Pa = 0.0;      // deepest reduction since the last release
  bool in_emergency = false;              // an emergency holds until a release
  bool last_wave_applied = false;         // the last command applied or graduated the brake
  // No command has set a phase yet (automatic or independent): every cylinder is
  // empty, and the force evaluation skips the brake.
  bool idle = true;
};

// Pressure of a phase at time t (>= t0), Eq. (6) and its emergency and release forms.
double PhasePressure(const AirBrakeCurves& c, const BrakePhase& ph, double t);
// Pressure in a cylinder at time t (0 before any command): the phase in force at t
// (inline: the force evaluation asks it of every vehicle, mostly of empty cylinders).
inline double CylinderPressure(const AirBrakeCurves& c, const CylinderState& cyl, double t) {
  for (int i = cyl.count - 1; i >= 0; --i)
    if (t >= cyl.phases[i].t0) return PhasePressure(c, cyl.phases[i], t);
  return cyl.count > 0 ? cyl.phases[0].p0 : 0.0;
}

// Distances along the train from the lead's front to each vehicle's centre (s_i).
std::vector<double> BrakePipePositions(const std::vector<double>& length_m);

// Eq. (3) delay and k_i (vehicles to the nearest source) for vehicle i.
double SignalDelay(const std::vector<BrakeSource>& sources, const std::vector<double>& s_m, std::size_t i,
                   double v_air_mps, int* k_nearest = nullptr);

// Applies a new command at time t: computes every vehicle's delay and target phase.
void ApplyBrakeCommand(const AirBrakeParams& p, const std::vector<double>& s_m, const BrakeCommand& cmd,
                       double t, AirBrakeState& st);

// Brake force magnitude (N) from cylinder pressure and speed.
double BrakeForce(const BrakeRigging& r, double p_Pa, double speed_mps);

// "" if usable, else what is wrong (names the field and the allowed range).
std::string ValidateAirBrake(const AirBrakeParams& p, std::size_t n_vehicles);
std::string ValidateBrakeCommand(const AirBrakeCurves& c, const BrakeCommand& cmd);

}  // namespace haulsim
