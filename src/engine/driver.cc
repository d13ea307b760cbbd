#include "engine/driver.h"

#include <algorithm>
#include <cmath>

#include "engine/forces.h"
#include "engine/train_model.h"
#include "engine/units.h"

namespace haulsim {

namespace {

// Force (N) the train needs from its locomotives to hold speed v with vehicle i at
// x_i + shift: propulsion and curving resistance less gravity (negative: it must
// brake). Davis, 600/R and m g i of docs/model.md.
double HoldingForce(const TrainModel& m, const double* x, double shift_m, double v) {
  double need = 0.0;
  for (std::size_t i = 0; i < m.n_vehicles(); ++i) {
    const double s = x[i] + shift_m;
    need += PropulsionResistance(m.davis[i], m.mass_kg[i], v) + CurvingResistance(m.mass_kg[i], m.route.CurveRadius(s)) -
            GravityForce(m.mass_kg[i], m.route.Grade(s));
  }
  return need;
}

// Deceleration the train can count on with dynamic brake alone at speed v over
// track of mean grade `grade` (+ rising): the planned fraction of the locomotives'
// full dynamic brake, plus the resistance at v, plus gravity, over the train's
// inertia. resistance_N holds the train's Davis resistance at 0, 1 and 2 m/s (it
// is a quadratic in v, so three values give it exactly).
double DynamicBrakeDeceleration(const TrainModel& m, const double resistance_N[3], double inertia_kg, double mass_kg,
                                double v, double grade) {
  const AutoDriverParams& p = m.driving.driver;
  double force = 0.0;
  for (std::size_t j = 0; j < m.locos.size(); ++j)
    force += p.brake_capability_fraction * DynamicBrakeForce(m.locos[j], m.mass_kg[m.loco_vehicle[j]], 1.0, v);
  const double r0 = resistance_N[0], r1 = resistance_N[1], r2 = resistance_N[2];
  const double c = 0.5 * (r2 - 2.0 * r1 + r0), b = r1 - r0 - c;  // R(v) = r0 + b v + c v^2
  force += r0 + b * v + c * v * v - GravityForce(mass_kg, grade);
  return force / inertia_kg;
}

}  // namespace

double BrakingPlan::At(double s_m) const {
  if (v_mps.empty()) return 0.0;
  const double u = (s_m - s0_m) / ds_m;
  if (u <= 0.0) return v_mps.front();
  const std::size_t k = static_cast<std::size_t>(u);
  if (k + 1 >= v_mps.size()) return v_mps.back();
  const double f = u - static_cast<double>(k);
  return v_mps[k] + f * (v_mps[k + 1] - v_mps[k]);
}

BrakingPlan PlanSpeeds(const TrainModel& m) {
  const AutoDriverParams& p = m.driving.driver;
  const Route& r = m.route;
  const double L = m.train_length_m(), b = p.planning_deceleration_mps2;
  double res[3] = {0.0, 0.0, 0.0}, inertia = 0.0, mass = 0.0;
  for (std::size_t i = 0; i < m.n_vehicles(); ++i) {
    for (int k = 0; k < 3; ++k) res[k] += PropulsionResistance(m.davis[i], m.mass_kg[i], static_cast<double>(k));
    inertia += m.inertia_kg[i];
    mass += m.mass_kg[i];
  }
  BrakingPlan plan;
  plan.s0_m = r.start_m();
  plan.inertia_kg = inertia;
  const std::size_t n = static_cast<std::size_t>(std::ceil(r.length_m() / plan.ds_m)) + 1;
  plan.v_mps.assign(n, 0.0);
  // backward from the route end: v_k = min(cap_k, sqrt(v_{k+1}^2 + 2 a_k ds)), the
  // cap the lowest limit under the train (front at s_k) less the margin, a_k the
  // dynamic-brake deceleration over the train's mean grade there, at v_{k+1}
  for (std::size_t k = n; k-- > 0;) {
    const double s = std::min(plan.s0_m + static_cast<double>(k) * plan.ds_m, r.end_m());
    const double rear = std::max(r.start_m(), s - L);
    const double cap = std::max(0.0, r.MinSpeedLimit(rear, s) - p.speed_margin_mps);
    if (k + 1 == n) {
      plan.v_mps[k] = cap;
      continue;
    }
    const double grade = s > rear ? (r.Elevation(s) - r.Elevation(rear)) / (s - rear) : r.Grade(s);
    const double v_next = plan.v_mps[k + 1];
    const double a = std::clamp(DynamicBrakeDeceleration(m, res, inertia, mass, v_next, grade), 0.1 * b, b);
    plan.v_mps[k] = std::min(cap, std::sqrt(v_next * v_next + 2.0 * a * plan.ds_m));
  }
  return plan;
}

double TargetSpeed(const TrainModel& m, const BrakingPlan& plan, double s_front) {
  const AutoDriverParams& p = m.driving.driver;
  double target = plan.At(s_front);
  if (p.stop_at_end) {
    const double d = m.route.end_m() - p.stop_margin_m - s_front;
    target = std::min(target, d > 0.0 ? std::sqrt(2.0 * p.stop_deceleration_mps2 * d) : 0.0);
  }
  return std::max(target, 0.0);
}

Controls AutoDrive(const TrainModel& m, const double* x, const double* v, double t, DriverState& d) {
  const AutoDriverParams& p = m.driving.driver;
  const double s_front = x[0] + 0.5 * m.length_m[0];
  const double speed = v[0];
  if (d.plan.v_mps.empty()) d.plan = PlanSpeeds(m);
  const double target = TargetSpeed(m, d.plan, s_front);
  d.target_mps = target;
  // the speed control aims at the plan anticipation_s ahead where that is lower: the
  // handle takes that long to move from power to full brake (the air brake below
  // still answers to the plan here)
  // (a train rolling back looks at where it is, not behind it)
  const double lookahead_m = std::max(0.0, speed) * p.anticipation_s;
  const double s_ahead = s_front + lookahead_m;
  const double aim = std::min(target, d.plan.At(s_ahead));

  // feed-forward: force the train needs to hold its speed, and what the locos can
  // give. Anticipation: where the train will need more braking within
  // anticipation_s (a descent ahead), the dynamic brake comes in now, since the
  // handle takes that long to reach it.
  double need = HoldingForce(m, x, 0.0, speed), traction_cap = 0.0, brake_cap = 0.0;
  if (p.anticipation_s > 0.0) need = std::min(need, HoldingForce(m, x, lookahead_m, speed));
  // and the force to follow the plan where it falls (a braking curve): the inertia
  // times the deceleration dv/dt = v dv_plan/ds it asks of the train at this speed
  if (aim > 0.0 && aim >= speed - p.apply_overspeed_mps) {
    const double slope = (d.plan.At(s_ahead + d.plan.ds_m) - d.plan.At(s_ahead)) / d.plan.ds_m;
    if (slope < 0.0) need += d.plan.inertia_kg * speed * slope;
  }
  for (std::size_t j = 0; j < m.locos.size(); ++j) {
    const double mass = m.mass_kg[m.loco_vehicle[j]];
    traction_cap += TractiveForce(m.locos[j], mass, 1.0, speed);
    brake_cap += DynamicBrakeForce(m.locos[j], mass, 1.0, speed);
  }
  double ff = 0.0;
  if (need > 0.0 && traction_cap > 0.0) ff = need / traction_cap;
  if (need < 0.0 && brake_cap > 0.0) ff = need / brake_cap;

  const double err = aim - speed;
  const double dt = p.control_interval_s;
  double demand = ff + p.gain_per_mps * err + p.integral_gain_per_m * d.integral;
  // anti-windup: integrate only while the demand is not saturated
  if (std::abs(demand) < 1.0) d.integral += err * dt;
  demand = std::clamp(demand, -1.0, 1.0);
  // never power a train rolling backwards (traction acts along the motion)
  if (speed < 0.0) demand = std::min(demand, 0.0);
  // the final stop: at the stopping point, or under the final application (which may
  // halt the train a few metres short of it)
  if ((target <= 0.0 || d.final_stop_brake) && speed <= 0.5) d.stopping = true;
  if (d.stopping) demand = speed > 0.0 ? -1.0 : 0.0;
  if (demand <= -1.0 && err < -0.5) ++d.db_saturated_steps;

  // air brake (cycle braking): apply, graduate, release, recharge
  BrakeCommand brake;
  if (p.use_air_brake && m.air_brake.enabled) {
    const AirBrakeCurves& c = m.air_brake.curves;
    const double over = speed - target;
    const double to_stop = m.route.end_m() - p.stop_margin_m - s_front;
    if (p.stop_at_end && !d.final_stop_brake && speed > 0.5 &&
        to_stop <= speed * speed / (2.0 * p.stop_deceleration_mps2)) {
      d.final_stop_brake = true;  // the final stop: a minimum service application held to the stop
      if (d.reduction_Pa == 0.0) {
        d.reduction_Pa = c.min_service_reduction_Pa;
        d.applied_s = d.brake_changed_s = t;
      }
    }
    if (!d.final_stop_brake) {
      if (d.reduction_Pa == 0.0) {
        // only once the dynamic brake is at full: before that, it is the brake to use
        if (demand <= -1.0 && d.handle <= -1.0 && over > p.apply_overspeed_mps &&
            t - d.released_s >= p.recharge_time_s) {
          d.reduction_Pa = c.min_service_reduction_Pa;
          d.applied_s = d.brake_changed_s = t;
        }
      } else if (over < -p.release_underspeed_mps && t - d.applied_s >= p.min_hold_s) {
        d.reduction_Pa = 0.0;
        d.released_s = t;
      } else if (over > p.apply_overspeed_mps && t - d.brake_changed_s >= p.graduate_interval_s &&
                 d.reduction_Pa < c.full_service_reduction_Pa) {
        d.reduction_Pa = std::min(c.full_service_reduction_Pa, d.reduction_Pa + p.graduate_step_Pa);
        d.brake_changed_s = t;
      }
    }
    // no power while the cylinders are still venting after a release
    if (d.reduction_Pa == 0.0 && t - d.released_s < p.release_traction_delay_s) demand = std::min(demand, 0.0);
    brake.reduction_Pa = d.reduction_Pa;
    // while the air brake is on, no power against it, and full dynamic brake so the
    // application can be released soon
    if (d.reduction_Pa > 0.0) demand = d.final_stop_brake ? std::min(demand, 0.0) : -1.0;
  }

  // rate-limited handle with an idle dwell between power and brake
  const double step = p.handle_rate_per_s * dt;
  double h = d.handle;
  const bool crossing = (h > 0.0 && demand < 0.0) || (h < 0.0 && demand > 0.0);
  if (crossing) {
    h = h > 0.0 ? std::max(0.0, h - step) : std::min(0.0, h + step);
    if (h == 0.0) d.idle_since_s = t;
  } else if (h == 0.0 && demand != 0.0 && t - d.idle_since_s < p.coast_time_s) {
    // dwell at idle
  } else {
    h += std::clamp(demand - h, -step, step);
    if (h == 0.0) d.idle_since_s = t;
  }
  d.handle = h;
  Controls c;
  c.traction = std::max(h, 0.0);
  c.dynamic_brake = std::max(-h, 0.0);
  c.brake = brake;
  return c;
}

}  // namespace haulsim
