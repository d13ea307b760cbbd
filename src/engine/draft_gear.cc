#include "engine/draft_gear.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <sstream>

#include "engine/exp.h"

namespace haulsim {

void SplitSlack(DraftGearParams& p) {
  p.draft.slack_m = p.slack_m * p.slack_draft_fraction;
  p.buff.slack_m = p.slack_m * (1.0 - p.slack_draft_fraction);
}
namespace {

const GearSide& SideOf(const DraftGearParams& p, double delta_m) {
  return delta_m >= 0.0 ? p.draft : p.buff;
}

// Table force at travel u beyond the slack, extended past its last point by the
// limiting stiffness (the gear is solid there).
double TableForce(const PiecewiseLinear& t, double k_lim, double u, double* slope) {
  const double x_end = t.x().back();
  if (u > x_end) {
    if (slope) *slope = k_lim;
    return t.y().back() + k_lim * (u - x_end);
  }
  if (slope) *slope = t.Slope(u);
  return t(u);
}

}  // namespace

SideConstants DeriveSide(const GearSide& s) {
  SideConstants k;
  k.slack_m = s.slack_m;
  k.engagement_m = s.engagement_m;
  k.travel_m = s.travel_m;
  k.preload_N = s.preload_N;
  k.ramp_slope_N_per_m = s.preload_N / s.engagement_m;
  k.span_N = s.spring_force_full_N - s.preload_N;
  k.spring_travel_m = s.travel_m - s.engagement_m;
  k.spring_exponent = s.spring_exponent;
  k.spring_exponent_m1 = s.spring_exponent - 1.0;
  k.exponent_kind = s.spring_exponent == 1.0 ? 1 : s.spring_exponent == 2.0 ? 2 : 0;
  k.spring_force_full_N = s.spring_force_full_N;
  k.limiting_stiffness_N_per_m = s.limiting_stiffness_N_per_m;
  k.tan_wedge_angle = s.tan_wedge_angle;
  k.mu_kinetic = s.mu_kinetic;
  k.mu_drop = s.mu_static - s.mu_kinetic;
  k.stribeck_velocity_mps = s.stribeck_velocity_mps;
  return k;
}

ConnectionConstants DeriveConnection(const DraftGearParams& p) {
  ConnectionConstants c;
  c.draft = DeriveSide(p.draft);
  c.buff = DeriveSide(p.buff);
  c.model = p.model;
  c.smoothing = p.smoothing;
  c.smoothing_shape = p.smoothing_shape;
  c.smoothing_velocity_mps = p.smoothing_velocity_mps;
  for (auto [k, side, sign] : {std::tuple{&c.draft, &p.draft, 1.0}, std::tuple{&c.buff, &p.buff, -1.0}}) {
    if (p.model == DraftGearModel::kLookupTable && !side->loading_table.empty() && !side->unloading_table.empty())
      k->table_end_m = std::min(side->loading_table.x().back(), side->unloading_table.x().back());
    k->engagement_bound_N_per_m = StiffnessBound(p, sign * (side->slack_m + 0.5 * side->engagement_m));
  }
  return c;
}

namespace {

// r^(n-1) of the power-law spring; for n = 1 and 2 without pow (pow(r, 0) = 1 and
// pow(r, 1) = r exactly).
inline double SpringPower(const SideConstants& k, double r) {
  switch (k.exponent_kind) {
    case 1: return 1.0;
    case 2: return r;
    default: return std::pow(r, k.spring_exponent_m1);
  }
}

inline double Spring(const SideConstants& k, double d_m, double& slope) {
  // F_s of Eq. (1): slack, preload ramp, power-law spring; saturates at full travel.
  const double u = d_m - k.slack_m;
  const double e = k.engagement_m;
  if (u <= 0.0) {
    slope = 0.0;
    return 0.0;
  }
  if (u < e) {
    slope = k.ramp_slope_N_per_m;
    return slope * u;
  }
  if (u < k.travel_m) {
    // F_s = F_pre + (F_full - F_pre) r^n, r = (u - e) / (T - e)
    const double r = (u - e) / k.spring_travel_m;
    const double rn1 = SpringPower(k, r);
    slope = k.span_N * k.spring_exponent * rn1 / k.spring_travel_m;
    return k.preload_N + k.span_N * rn1 * r;
  }
  slope = 0.0;
  return k.spring_force_full_N;
}

inline double Solid(const SideConstants& k, double d_m, double& slope) {
  // limiting stiffness once the gears are solid (no wedge friction on this part)
  const double over = d_m - k.slack_m - k.travel_m;
  if (over <= 0.0) {
    slope = 0.0;
    return 0.0;
  }
  slope = k.limiting_stiffness_N_per_m;
  return k.limiting_stiffness_N_per_m * over;
}

inline double Friction(const SideConstants& k, double speed_mps, double& slope) {
  // Stribeck-like decay from the static to the kinetic value:
  // mu(v) = mu_k + (mu_s - mu_k) exp(-|v| / v_s).
  const double ex = Exp(-speed_mps / k.stribeck_velocity_mps);
  slope = -k.mu_drop * ex / k.stribeck_velocity_mps;
  return k.mu_kinetic + k.mu_drop * ex;
}

inline double Weight(Smoothing smoothing, SmoothingShape shape, double v0, double q, double& slope) {
  // Transitional characteristic of Fig. 4 of [Wu2014]: the band [-v0, 0] (improved:
  // loading keeps full friction up to q = 0) or [-v0, v0] (traditional)
  slope = 0.0;
  const bool improved = smoothing == Smoothing::kImproved;
  if (q >= (improved ? 0.0 : v0)) return 1.0;
  if (q <= -v0) return -1.0;
  if (shape == SmoothingShape::kCubic) {
    // the same band with a smoothstep in place of the line: w and dw/dq continuous
    const double width = improved ? v0 : 2.0 * v0;
    const double t = (q + v0) / width;
    slope = 12.0 * t * (1.0 - t) / width;  // d/dq of -1 + 2 t^2 (3 - 2 t)
    return -1.0 + 2.0 * (t * t * (3.0 - 2.0 * t));
  }
  if (improved) {
    slope = 2.0 / v0;
    return 1.0 + 2.0 * q / v0;
  }
  slope = 1.0 / v0;  // linear through zero
  return q / v0;
}

// Eq. (1) of [Wu2014] (or the table model) on the side k of the connection, the one
// delta loads (p supplies the tables of the look-up-table model).
inline ConnectionForce Connection(const SideConstants& k, DraftGearModel model, Smoothing smoothing,
                                  SmoothingShape shape, double v0, const DraftGearParams& p, double delta,
                                  double delta_dot) {
  ConnectionForce out;
  const double s = delta >= 0.0 ? 1.0 : -1.0;
  const double d = std::abs(delta);
  if (d <= k.slack_m) return out;  // inside the slack: no force
  const double q = s * delta_dot;    // loading velocity, > 0 when |delta| grows
  double dw_dq = 0.0;
  const double w = Weight(smoothing, shape, v0, q, dw_dq);

  if (model == DraftGearModel::kLookupTable) {
    const GearSide& side = SideOf(p, delta);
    const double u = d - side.slack_m;
    double dL = 0.0, dU = 0.0;
    const double L = TableForce(side.loading_table, side.limiting_stiffness_N_per_m, u, &dL);
    const double U = TableForce(side.unloading_table, side.limiting_stiffness_N_per_m, u, &dU);
    const double a = 0.5 * (1.0 + w), b = 0.5 * (1.0 - w);
    out.F_N = s * (a * L + b * U);
    out.dF_ddelta = a * dL + b * dU;
    out.dF_dvelocity = 0.5 * (L - U) * dw_dq;
    return out;
  }

  // Eq. (1) of [Wu2014]: F_c = F_s tan(theta) / (tan(theta) - mu w), w = +1 loading.
  double dFs = 0.0, dFsolid = 0.0, dmu = 0.0;
  const double Fs = Spring(k, d, dFs);
  const double Fsolid = Solid(k, d, dFsolid);
  const double speed = std::abs(delta_dot);
  const double mu = Friction(k, speed, dmu);
  const double tan_theta = k.tan_wedge_angle;
  const double mu_w = mu * w;
  const double denom = tan_theta - mu_w;
  const double phi = tan_theta / denom;
  const double sgn_v = delta_dot > 0.0 ? 1.0 : (delta_dot < 0.0 ? -1.0 : 0.0);
  const double dmuw_dv = dmu * sgn_v * w + mu * dw_dq * s;
  const double dphi_dv = tan_theta * dmuw_dv / (denom * denom);
  out.F_N = s * (Fs * phi + Fsolid);
  out.dF_ddelta = dFs * phi + dFsolid;
  out.dF_dvelocity = s * Fs * dphi_dv;
  return out;
}

}  // namespace

double SpringForce(const GearSide& s, double d_m, double* slope) {
  // F_s of Eq. (1): slack, preload ramp, power-law spring; saturates at full travel.
  double dF = 0.0;
  const double F = Spring(DeriveSide(s), d_m, dF);
  if (slope) *slope = dF;
  return F;
}

double SolidForce(const GearSide& s, double d_m, double* slope) {
  double dF = 0.0;
  const double F = Solid(DeriveSide(s), d_m, dF);
  if (slope) *slope = dF;
  return F;
}

double StoredEnergy(const DraftGearParams& p, double delta_m) {
  const GearSide& s = SideOf(p, delta_m);
  const double d = std::abs(delta_m);
  const double u = d - s.slack_m;
  if (u <= 0.0) return 0.0;
  const double T = s.travel_m;
  const double over = u - T;
  const double solid = over > 0.0 ? 0.5 * s.limiting_stiffness_N_per_m * over * over : 0.0;
  if (p.model == DraftGearModel::kLookupTable) {
    const double x_end = s.unloading_table.x().back();
    if (u <= x_end) return s.unloading_table.Integral(u);
    const double o = u - x_end;
    return s.unloading_table.Integral(x_end) + s.unloading_table.y().back() * o +
           0.5 * s.limiting_stiffness_N_per_m * o * o;
  }
  const double e = s.engagement_m;
  const double n = s.spring_exponent;
  const double span = s.spring_force_full_N - s.preload_N;
  if (u < e) return 0.5 * s.preload_N * u * u / e;
  const double ramp = 0.5 * s.preload_N * e;
  const double uu = std::min(u, T);
  const double r = (uu - e) / (T - e);
  double E = ramp + s.preload_N * (uu - e) + span * (T - e) * std::pow(r, n + 1.0) / (n + 1.0);
  if (u > T) E += s.spring_force_full_N * (u - T) + solid;
  return E;
}

double StiffnessBound(const DraftGearParams& p, double delta_m) {
  const GearSide& s = SideOf(p, delta_m);
  const double d = std::abs(delta_m);
  if (d <= s.slack_m) return 0.0;
  if (p.model == DraftGearModel::kLookupTable) {
    double dL = 0.0, dU = 0.0;
    TableForce(s.loading_table, s.limiting_stiffness_N_per_m, d - s.slack_m, &dL);
    TableForce(s.unloading_table, s.limiting_stiffness_N_per_m, d - s.slack_m, &dU);
    return std::max(dL, dU);
  }
  double dFs = 0.0, dFsolid = 0.0;
  SpringForce(s, d, &dFs);
  SolidForce(s, d, &dFsolid);
  const double mu_max = std::max(s.mu_static, s.mu_kinetic);
  return dFs * s.tan_wedge_angle / (s.tan_wedge_angle - mu_max) + dFsolid;
}

double FrictionCoefficient(const GearSide& s, double speed_mps, double* slope) {
  // Stribeck-like decay from the static to the kinetic value.
  double dmu = 0.0;
  const double mu = Friction(DeriveSide(s), speed_mps, dmu);
  if (slope) *slope = dmu;
  return mu;
}

double BranchWeight(Smoothing smoothing, double v0, double q, double* slope, SmoothingShape shape) {
  // Transitional characteristic of Fig. 4 of [Wu2014].
  double dw = 0.0;
  const double w = Weight(smoothing, shape, v0, q, dw);
  if (slope) *slope = dw;
  return w;
}

ConnectionForce EvaluateConnection(const DraftGearParams& p, double delta, double delta_dot) {
  // Eq. (1) of [Wu2014] with the constants of the side delta loads
  return Connection(DeriveSide(SideOf(p, delta)), p.model, p.smoothing, p.smoothing_shape, p.smoothing_velocity_mps,
                    p, delta, delta_dot);
}

ConnectionForce EvaluateConnection(const ConnectionConstants& c, const DraftGearParams& p, double delta,
                                   double delta_dot) {
  // Eq. (1) of [Wu2014] with precomputed constants
  return Connection(delta >= 0.0 ? c.draft : c.buff, c.model, c.smoothing, c.smoothing_shape,
                    c.smoothing_velocity_mps, p, delta, delta_dot);
}

void EvaluateConnections(const ConnectionConstants* c, const DraftGearParams* p, std::size_t nc, const double* delta,
                         const double* delta_dot, double* F, double* dF_ddelta, double* dF_dvelocity) {
  // Eq. (1) of [Wu2014] for every connection
  auto one = [&](std::size_t i) {
    const ConnectionConstants& ci = c[i];
    return Connection(delta[i] >= 0.0 ? ci.draft : ci.buff, ci.model, ci.smoothing, ci.smoothing_shape,
                      ci.smoothing_velocity_mps, p[i], delta[i], delta_dot[i]);
  };
  if (!dF_ddelta && !dF_dvelocity) {
    // forces only: the compiler drops the derivative arithmetic (F is the same)
    for (std::size_t i = 0; i < nc; ++i) F[i] = one(i).F_N;
    return;
  }
  for (std::size_t i = 0; i < nc; ++i) {
    const ConnectionForce f = one(i);
    F[i] = f.F_N;
    if (dF_ddelta) dF_ddelta[i] = f.dF_ddelta;
    if (dF_dvelocity) dF_dvelocity[i] = f.dF_dvelocity;
  }
}

namespace {
void CheckSide(std::ostringstream& os, const char* name, const GearSide& s, DraftGearModel m) {
  auto bad = [&](const char* field, double v, const char* allowed) {
    if (os.tellp() > 0) os << "; ";
    os << name << "." << field << " = " << v << " (allowed: " << allowed << ")";
  };
  if (!(s.slack_m >= 0.0)) bad("slack", s.slack_m, ">= 0");
  if (!(s.limiting_stiffness_N_per_m > 0.0)) bad("limiting_stiffness", s.limiting_stiffness_N_per_m, "> 0");
  if (m == DraftGearModel::kLookupTable) {
    const std::string el = s.loading_table.Validate(), eu = s.unloading_table.Validate();
    if (!el.empty()) { if (os.tellp() > 0) os << "; "; os << name << ".loading table: " << el; }
    if (!eu.empty()) { if (os.tellp() > 0) os << "; "; os << name << ".unloading table: " << eu; }
    if (el.empty() && eu.empty()) {
      for (double x : s.loading_table.x()) {
        if (s.unloading_table(x) > s.loading_table(x) + 1e-9) {
          bad("unloading table", s.unloading_table(x), "at or below the loading table at every deflection");
          break;
        }
      }
      if (s.loading_table.x().front() != 0.0 || s.unloading_table.x().front() != 0.0)
        bad("table start", s.loading_table.x().front(), "tables start at deflection 0 (end of slack)");
    }
    return;
  }
  if (!(s.preload_N >= 0.0)) bad("preload", s.preload_N, ">= 0");
  if (!(s.engagement_m > 0.0)) bad("engagement", s.engagement_m, "> 0");
  if (!(s.travel_m > s.engagement_m)) bad("travel", s.travel_m, "> engagement travel");
  if (!(s.spring_force_full_N >= s.preload_N)) bad("spring_force_full", s.spring_force_full_N, ">= preload");
  if (!(s.spring_exponent >= 1.0 && s.spring_exponent <= 10.0)) bad("spring_exponent", s.spring_exponent, "[1, 10]");
  if (!(s.tan_wedge_angle > 0.0 && std::isfinite(s.tan_wedge_angle)))
    bad("tan_wedge_angle", s.tan_wedge_angle, "> 0 (wedge angle in (0, 90) degrees)");
  if (!(s.mu_static >= 0.0)) bad("mu_static", s.mu_static, ">= 0");
  if (!(s.mu_kinetic >= 0.0)) bad("mu_kinetic", s.mu_kinetic, ">= 0");
  if (!(s.stribeck_velocity_mps > 0.0)) bad("stribeck_velocity", s.stribeck_velocity_mps, "> 0");
  const double tan_theta = s.tan_wedge_angle;
  const double mu_max = std::max(s.mu_static, s.mu_kinetic);
  if (!(tan_theta > mu_max)) {
    if (os.tellp() > 0) os << "; ";
    os << name << ": tan(wedge_angle) = " << tan_theta << " must exceed the largest friction coefficient "
       << mu_max << " (Eq. (1) of [Wu2014] needs tan(theta) > |mu|; raise wedge_angle or lower mu)";
  }
}
}  // namespace

std::string ValidateDraftGear(const DraftGearParams& p) {
  std::ostringstream os;
  if (!(p.smoothing_velocity_mps > 0.0)) {
    os << "smoothing_velocity = " << p.smoothing_velocity_mps << " (allowed: > 0)";
  }
  CheckSide(os, "draft", p.draft, p.model);
  CheckSide(os, "buff", p.buff, p.model);
  return os.str();
}

}  // namespace haulsim
