// Compiled with -mavx2 -ffp-contract=off (src/engine/CMakeLists.txt): AVX2 selects,
// no fused multiply-adds, so every lane computes what the scalar code computes. The
// exception is the four-lane exp (Exp4) and its callers, compiled for FMA as well:
// they fuse exactly where glibc's exp does, so every lane computes what glibc's does.
#include "engine/connection_kernel.h"
#include "engine/step_loops.h"

#include <cstddef>
#include <cstdint>

#include <immintrin.h>  // only the FMA intrinsics, which are never out of line

namespace haulsim::kernel {

namespace {

// Four connections in GCC/Clang vector types: comparisons give lane masks (-1 or 0),
// `m ? a : b` keeps a where m is set, and every operation is the IEEE operation of
// the scalar code lane by lane.
constexpr std::size_t kLanes = 4;
typedef double Vd __attribute__((vector_size(32)));
typedef std::int64_t Vm __attribute__((vector_size(32)));

inline Vd Load(const double* p) {
  Vd v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void Store(double* p, Vd v) { __builtin_memcpy(p, &v, sizeof v); }
inline Vd Abs(Vd x) { return (Vd)((Vm)x & INT64_MAX); }
inline Vd Splat(double x) { return Vd{x, x, x, x}; }  // exact, -0.0 too
// 1 where every lane of the mask is set
inline bool All(Vm m) { return __builtin_ia32_movmskpd256((Vd)m) == 0xF; }

// Connection() of draft_gear.cc with its branches as selects; each expression keeps
// the operand order of that function.
template <bool kDerivatives>
std::size_t Pass(const BatchPointers& b, std::size_t n, const double* delta, const double* rate, const double* ex_in,
                 double* F_out, double* dFd_out, double* dFv_out) {
  const SidePointers& D = b.draft;
  const SidePointers& B = b.buff;
  const Vd zero = Splat(0.0), one = Splat(1.0), minus_one = Splat(-1.0);
  const Vd two = Splat(2.0), three = Splat(3.0), twelve = Splat(12.0);
  const std::size_t end = n - n % kLanes;
  for (std::size_t i = 0; i < end; i += kLanes) {
    const Vd dl = Load(delta + i), dd = Load(rate + i);
    const Vm dr = dl >= zero;
    // the side delta loads
    auto pick = [&](const double* a, const double* c) { return dr ? Load(a + i) : Load(c + i); };
    const Vd s = dr ? one : minus_one;
    const Vd d = Abs(dl);
    const Vd slack = pick(D.slack, B.slack);
    const Vm engaged = (d <= slack) == 0;  // inside the slack: no force
    const Vd q = s * dd;                   // loading velocity
    // branch weight (Weight): the line through the band, clamped to [-1, 1]
    const Vd v0 = Load(b.v0 + i), scale = Load(b.weight_scale + i);
    Vd w = Load(b.weight_offset + i) + scale * q / v0;
    w = w > one ? one : w;
    w = w < minus_one ? minus_one : w;
    const Vd top = Load(b.band_top + i);
    const Vm in_band = (q < top) & (q > -v0);
    Vd dw_dq = in_band ? Load(b.weight_slope + i) : zero;  // scale / v0
    if (b.any_cubic) {
      // the cubic shape (Weight): the smoothstep of t = (q + v0) / width within the band
      const Vd width = top + v0;  // v0 or 2 v0, exactly (Weight's width)
      const Vd t = (q + v0) / width;
      Vd wc = minus_one + two * (t * t * (three - two * t));
      wc = q >= top ? one : (q <= -v0 ? minus_one : wc);
      const Vd slope_c = in_band ? twelve * t * (one - t) / width : zero;
      const Vm cubic = Load(b.cubic + i) != zero;
      w = cubic ? wc : w;
      dw_dq = cubic ? slope_c : dw_dq;
    }
    // spring F_s (Spring): preload ramp, power-law spring, saturation at full travel
    const Vd u = d - slack;
    const Vd e = pick(D.engagement, B.engagement);
    const Vd T = pick(D.travel, B.travel);
    const Vd st = pick(D.spring_travel, B.spring_travel);
    const Vd span = pick(D.span, B.span);
    const Vd ramp = pick(D.ramp_slope, B.ramp_slope);
    const Vd r = (u - e) / st;
    const Vd rn1 = pick(D.quadratic, B.quadratic) != zero ? r : one;
    const Vm on_ramp = u < e, on_spring = u < T;
    const Vd Fs = on_ramp ? ramp * u : (on_spring ? pick(D.preload, B.preload) + span * rn1 * r : pick(D.full, B.full));
    // solid part (Solid)
    const Vd over = u - T;
    const Vm solid = (over <= zero) == 0;
    const Vd k_lim = pick(D.limiting_stiffness, B.limiting_stiffness);
    const Vd Fsolid = solid ? k_lim * over : zero;
    // friction (Friction)
    const Vd ex = Load(ex_in + i);
    const Vd mu_drop = pick(D.mu_drop, B.mu_drop);
    const Vd mu = pick(D.mu_kinetic, B.mu_kinetic) + mu_drop * ex;
    const Vd tan_theta = pick(D.tan_theta, B.tan_theta);
    const Vd mu_w = mu * w;
    const Vd denom = tan_theta - mu_w;
    const Vd phi = tan_theta / denom;
    Store(F_out + i, engaged ? s * (Fs * phi + Fsolid) : zero);
    if constexpr (kDerivatives) {
      const Vd vs = pick(D.stribeck_velocity, B.stribeck_velocity);
      const Vd dmu = -mu_drop * ex / vs;
      const Vd dFs = on_ramp ? ramp : (on_spring ? span * pick(D.exponent, B.exponent) * rn1 / st : zero);
      const Vd dFsolid = solid ? k_lim : zero;
      const Vd sgn_v = dd > zero ? one : (dd < zero ? minus_one : zero);
      const Vd dmuw_dv = dmu * sgn_v * w + mu * dw_dq * s;
      const Vd dphi_dv = tan_theta * dmuw_dv / (denom * denom);
      Store(dFd_out + i, engaged ? dFs * phi + dFsolid : zero);
      Store(dFv_out + i, engaged ? s * Fs * dphi_dv : zero);
    }
  }
  return end;
}

}  // namespace

std::size_t PassAvx2(const BatchPointers& b, std::size_t n, const double* delta, const double* rate,
                     const double* ex, double* F, double* dF_ddelta, double* dF_dvelocity) {
  return dF_ddelta ? Pass<true>(b, n, delta, rate, ex, F, dF_ddelta, dF_dvelocity)
                   : Pass<false>(b, n, delta, rate, ex, F, nullptr, nullptr);
}

void StribeckArgumentsAvx2(const BatchPointers& b, std::size_t begin, std::size_t end, const double* delta,
                           const double* rate, double* ex, unsigned* engaged, std::size_t* n_engaged) {
  const SidePointers& D = b.draft;
  const SidePointers& B = b.buff;
  const Vd zero = Splat(0.0);
  std::size_t m = *n_engaged;
  for (std::size_t i = begin; i < end; i += kLanes) {
    const Vd dl = Load(delta + i);
    const Vm dr = dl >= zero;
    const Vm out = (Abs(dl) <= (dr ? Load(D.slack + i) : Load(B.slack + i))) == 0;
    const Vd vs = dr ? Load(D.stribeck_velocity + i) : Load(B.stribeck_velocity + i);
    Store(ex + i, out ? -Abs(Load(rate + i)) / vs : zero);
    // the indices of the lanes out of their slack, appended without branches
    for (std::size_t k = 0; k < kLanes; ++k) {
      engaged[m] = static_cast<unsigned>(i + k);
      m += out[k] != 0;
    }
  }
  *n_engaged = m;
}

namespace {

// exp four lanes at a time, operation for operation glibc's exp (sysdeps/ieee754/
// dbl-64/e_exp.c, 2018 on) as its FMA code runs it: x = k ln 2 / 128 + r with k the
// nearest integer to 128 x / ln 2 (|r| <= ln 2 / 256), exp(x) = 2^(k/128) exp(r),
// 2^(k/128) from the table and exp(r) - 1 by a polynomial of degree 5. The fused
// multiply-adds are where that code has them. Lanes with |x| < 2^-54 give 1 + x, as glibc returns; those
// glibc takes its slow path for (|x| >= 512, infinities, NaN) call exp.
constexpr double kInvLn2N = 0x1.71547652b82fep+7;  // 128 / ln 2
constexpr double kNegLn2HiN = -0x1.62e42fefa0000p-8;
constexpr double kNegLn2LoN = -0x1.cf79abc9e3b3ap-47;  // -ln 2 / 128 = hi + lo
constexpr double kShift = 0x1.8p52;                     // rounds to an integer
constexpr double kC2 = 0x1.ffffffffffdbdp-2, kC3 = 0x1.555555555543cp-3, kC4 = 0x1.55555cf172b91p-5,
                 kC5 = 0x1.1111167a4d017p-7;
typedef std::uint64_t Vu __attribute__((vector_size(32)));

__attribute__((target("avx2,fma"))) inline Vd Exp4(Vd x, const std::uint64_t* table) {
  const Vm t = (Vm)(((Vu)x >> 52) & 0x7ff) - 0x3c9;  // exponent, from 2^-54 up
  const Vd kd_shifted = _mm256_fmadd_pd(x, Splat(kInvLn2N), Splat(kShift));
  const Vu ki = (Vu)kd_shifted;
  const Vd kd = kd_shifted - Splat(kShift);
  Vd r = _mm256_fmadd_pd(kd, Splat(kNegLn2HiN), x);
  r = _mm256_fmadd_pd(kd, Splat(kNegLn2LoN), r);
  const Vu index = (ki & 127) * 2;
  const Vd tail = (Vd)Vu{table[index[0]], table[index[1]], table[index[2]], table[index[3]]};
  const Vu scale_bits =
      Vu{table[index[0] + 1], table[index[1] + 1], table[index[2] + 1], table[index[3] + 1]} + (ki << 45);
  const Vd p23 = _mm256_fmadd_pd(r, Splat(kC3), Splat(kC2));
  const Vd r2 = r * r;
  const Vd p45 = _mm256_fmadd_pd(r, Splat(kC5), Splat(kC4));
  const Vd sum = _mm256_fmadd_pd(p23, r2, r + tail);
  const Vd tmp = _mm256_fmadd_pd(r2 * r2, p45, sum);
  const Vd scale = (Vd)scale_bits;
  Vd y = _mm256_fmadd_pd(scale, tmp, scale);
  y = t < 0 ? Splat(1.0) + x : y;
  const Vm slow = t > 0x3e;
  if (__builtin_ia32_movmskpd256((Vd)slow) != 0)
    for (std::size_t k = 0; k < kLanes; ++k)
      if (slow[k]) y[k] = __builtin_exp(x[k]);
  return y;
}

}  // namespace

__attribute__((target("avx2,fma"))) void ExpAvx2Fma(const std::uint64_t* table, const double* x, double* y,
                                                    std::size_t n) {
  for (std::size_t i = 0; i < n; i += kLanes) Store(y + i, Exp4(Load(x + i), table));
}

__attribute__((target("avx2,fma"))) void StribeckExpAvx2(const BatchPointers& b, std::size_t begin,
                                                         std::size_t end, const double* delta, const double* rate,
                                                         const std::uint64_t* table, double* ex) {
  const SidePointers& D = b.draft;
  const SidePointers& B = b.buff;
  const Vd zero = Splat(0.0);
  for (std::size_t i = begin; i < end; i += kLanes) {
    const Vd dl = Load(delta + i);
    const Vm dr = dl >= zero;
    const Vm out = (Abs(dl) <= (dr ? Load(D.slack + i) : Load(B.slack + i))) == 0;
    const Vd vs = dr ? Load(D.stribeck_velocity + i) : Load(B.stribeck_velocity + i);
    Store(ex + i, Exp4(out ? -Abs(Load(rate + i)) / vs : zero, table));
  }
}

__attribute__((target("avx2,fma"))) std::size_t CylinderPressuresAvx2(const CylinderState* cylinders,
                                                                      std::size_t begin, std::size_t end, double t,
                                                                      const BrakeCurveConstants& c,
                                                                      const std::uint64_t* table, double* p_cyl) {
  const Vd zero = Splat(0.0), t1 = Splat(c.first_stage_time_s), stage = Splat(c.first_stage_Pa);
  for (std::size_t i = begin; i < end; i += kLanes) {
    // CylinderPressure: the last phase that has started. Mostly every lane is in its
    // last phase, read straight; otherwise the phase is found lane by lane.
    Vd t0, p0, target, beta, stage_end, before = zero;
    Vm started, emergency;
    const CylinderState* g = cylinders + i;
    const int c0 = g[0].count, c1 = g[1].count, c2 = g[2].count, c3 = g[3].count;
    bool in_last = (c0 > 0) & (c1 > 0) & (c2 > 0) & (c3 > 0);
    if (in_last) {
      const BrakePhase &a0 = g[0].phases[c0 - 1], &a1 = g[1].phases[c1 - 1], &a2 = g[2].phases[c2 - 1],
                       &a3 = g[3].phases[c3 - 1];
      t0 = Vd{a0.t0, a1.t0, a2.t0, a3.t0};
      started = Splat(t) >= t0;
      in_last = All(started);
      if (in_last) {
        emergency = Vm{a0.emergency, a1.emergency, a2.emergency, a3.emergency} != 0;
        const Vm kept = Vm{a0.has_first_stage_end, a1.has_first_stage_end, a2.has_first_stage_end,
                           a3.has_first_stage_end} != 0;
        if (__builtin_ia32_movmskpd256((Vd)(emergency & ~kept)) != 0) return i;
        p0 = Vd{a0.p0, a1.p0, a2.p0, a3.p0};
        target = Vd{a0.target, a1.target, a2.target, a3.target};
        beta = Vd{a0.beta, a1.beta, a2.beta, a3.beta};
        stage_end = Vd{a0.first_stage_end_Pa, a1.first_stage_end_Pa, a2.first_stage_end_Pa, a3.first_stage_end_Pa};
      }
    }
    if (!in_last) {
      alignas(32) double lane[7][kLanes];  // t0, p0, target, beta, first-stage end, before, kind
      for (std::size_t k = 0; k < kLanes; ++k) {
        const CylinderState& cyl = cylinders[i + k];
        int j = cyl.count - 1;
        while (j >= 0 && !(t >= cyl.phases[j].t0)) --j;
        const BrakePhase& ph = cyl.phases[j < 0 ? 0 : j];
        if (j >= 0 && ph.emergency && !ph.has_first_stage_end) return i;
        lane[0][k] = ph.t0;
        lane[1][k] = ph.p0;
        lane[2][k] = ph.target;
        lane[3][k] = ph.beta;
        lane[4][k] = ph.first_stage_end_Pa;
        lane[5][k] = cyl.count > 0 ? ph.p0 : 0.0;                // before the first phase
        lane[6][k] = j < 0 ? 0.0 : (ph.emergency ? 2.0 : 1.0);  // not started, Eq. (6), emergency
      }
      t0 = Load(lane[0]);
      p0 = Load(lane[1]);
      target = Load(lane[2]);
      beta = Load(lane[3]);
      stage_end = Load(lane[4]);
      before = Load(lane[5]);
      const Vd kind = Load(lane[6]);
      started = kind != zero;
      emergency = kind == Splat(2.0);
    }
    // PhasePressure, both forms, with one exp per lane
    const Vd d = Splat(t) - t0;
    const Vd tau = zero < d ? d : zero;  // std::max(0.0, t - t0)
    const Vm first = tau <= t1;
    const Vd arg = emergency ? (first ? Splat(-c.first_stage_rate_per_s) * tau : -beta * (tau - t1))
                                  : -beta * tau;
    const Vd ex = Exp4(arg, table);
    // emergency: the first stage, clamped at the target, then the slower rise
    const Vd p1 = p0 < stage ? stage : p0;
    const Vd rise = p1 + (p0 - p1) * ex;
    const Vd pe = first ? (target < rise ? target : rise) : target + (stage_end - target) * ex;
    // Eq. (6), or the release towards the vent offset, clamped between p0 and target
    const Vd goal = (target == zero) & (p0 > zero) ? Splat(-c.release_vent_offset_Pa) : target;
    const Vd pn = goal + (p0 - goal) * ex;
    const Vd lo = target < p0 ? target : p0, hi = p0 < target ? target : p0;
    const Vd pc = pn < lo ? lo : (hi < pn ? hi : pn);
    const Vd p = started ? (emergency ? pe : pc) : before;
    const Vd independent = Load(p_cyl + i);
    Store(p_cyl + i, p < independent ? independent : p);
  }
  return end;
}

namespace {

// GearRegion (draft_gear.h) of a wedge-spring connection, as a double: 0 inside the
// slack, 1 on the preload ramp, 2 on the spring, 3 solid, signed by the side.
inline Vd Region(const BatchPointers& b, std::size_t j, Vd delta) {
  const Vm dr = delta >= Splat(0.0);
  const SidePointers& D = b.draft;
  const SidePointers& B = b.buff;
  const Vd slack = dr ? Load(D.slack + j) : Load(B.slack + j);
  const Vd e = dr ? Load(D.engagement + j) : Load(B.engagement + j);
  const Vd T = dr ? Load(D.travel + j) : Load(B.travel + j);
  const Vd u = (dr ? delta : -delta) - slack;
  const Vd mag = u <= Splat(0.0) ? Splat(0.0) : (u < e ? Splat(1.0) : (u < T ? Splat(2.0) : Splat(3.0)));
  return dr ? mag : -mag;
}

inline Vd Max(Vd a, Vd b) { return a < b ? b : a; }  // std::max(a, b) lane by lane

}  // namespace

std::size_t ConnectionErrorsAvx2(const BatchPointers& b, std::size_t nc, const double* x_start, const double* x,
                                 const double* spacing, const double* ex, const double* ev,
                                 const double* ev_rate, const double* K_in,
                                 const double* C, double inv_tol_f, double tol_v, double* again,
                                 std::size_t* n_again, double* err_f, double* err_r) {
  const Vd zero = Splat(0.0);
  Vd f_max = zero, r_max = zero;
  Vm flagged = {0, 0, 0, 0};  // per lane, minus the count of connections flagged
  const std::size_t end = nc - nc % kLanes;
  for (std::size_t j = 0; j < end; j += kLanes) {
    const std::size_t i = j + 1;
    const Vd sp = Load(spacing + j);
    const Vd d0 = Load(x_start + j) - Load(x_start + i) - sp;
    const Vd d1 = Load(x + j) - Load(x + i) - sp;
    const Vd r0 = Region(b, j, d0), r1 = Region(b, j, d1);
    const Vm table = Load(b.table + j) != zero;
    const Vm in_slack = (r1 == zero) & (r0 == zero);
    const Vm reached = (r1 != zero) & (r0 != r1);  // the bound is taken in the scalar code
    const Vd eb = d1 >= zero ? Load(b.draft.engagement_bound + j) : Load(b.buff.engagement_bound + j);
    Vd K = in_slack ? eb : Load(K_in + j);
    K = table ? zero : K;
    const Vd dev_raw = Load(ev + i) - Load(ev + j);
    const Vd dev = (Vd)((Vm)dev_raw & INT64_MAX);
    const Vd dr_raw = Load(ev_rate + i) - Load(ev_rate + j);
    const Vd drate = (Vd)((Vm)dr_raw & INT64_MAX);
    const Vd dx = Load(ex + i) - Load(ex + j);
    const Vd ef = K * (Vd)((Vm)dx & INT64_MAX) + Load(C + j) * dev;
    // the largest errors first, over tolerance after the loop: a product with, or a
    // quotient by, a positive number is monotone in IEEE arithmetic, so the largest
    // of the quotients is the quotient of the largest
    f_max = Max(f_max, table ? zero : ef);
    r_max = Max(r_max, drate);
    const Vm redo = reached | table;
    Store(again + j, redo ? Splat(1.0) : zero);
    flagged += redo;
  }
  *n_again = static_cast<std::size_t>(-(flagged[0] + flagged[1] + flagged[2] + flagged[3]));
  f_max = f_max * inv_tol_f;
  r_max = r_max / tol_v;
  double f = *err_f, r = *err_r;
  for (std::size_t k = 0; k < kLanes; ++k) {
    f = f < f_max[k] ? f_max[k] : f;
    r = r < r_max[k] ? r_max[k] : r;
  }
  *err_f = f;
  *err_r = r;
  return end;
}

namespace {

// The resistance pass, with the brake force of BrakeForce (air_brake.cc) where kBraking.
template <bool kBraking>
std::size_t Vehicles(const VehiclePointers& k, const BrakePointers* r, std::size_t n, const double* v,
                     const double* drive, const double* curving, const unsigned char* stuck, const double* p_cyl,
                     double* hold, double* force, double* accel, double* propulsion_W, double* curving_W,
                     double* air_brake_W) {
  const Vd zero = Splat(0.0), one = Splat(1.0), minus_one = Splat(-1.0);
  const double g = 9.80665;  // units::kGravity_mps2 (units.h is not included here)
  const std::size_t end = n - n % kLanes;
  for (std::size_t i = 0; i < end; i += kLanes) {
    const Vd vi = Load(v + i);
    const Vd speed = Abs(vi);
    const Vd mass = Load(k.mass + i);
    // PropulsionResistance (forces.h): Davis in N/kN with v in km/h
    const Vd vk = (vi < zero ? -vi : vi) * 3.6;
    const Vd w0 = Load(k.davis_a + i) + Load(k.davis_b + i) * vk + Load(k.davis_c + i) * vk * vk;
    const Vd Rp = w0 / 1000.0 * mass * g;
    const Vd Rc = Load(curving + i) * mass * g;  // CurvingResistance
    Vd Fab = zero;
    if constexpr (kBraking) {
      // BrakeForce: the total shoe force, then the shoe friction mu(v, K)
      const Vd p = Load(p_cyl + i);
      const Vd shoe_total = p * Load(r->piston_area + i) * Load(r->rigging_ratio + i) * Load(r->efficiency + i);
      const Vd K = shoe_total / 1000.0 / Load(r->shoes + i);  // units::NToKn, per shoe
      const Vd vkmh = speed * 3.6;                              // units::MpsToKmh
      const Vd fd = Load(r->d + i), fb = Load(r->b + i);
      const Vd mu = Load(r->a + i) * (Load(r->p + i) * K + fb) / (Load(r->c + i) * K + fb) * (vkmh + fd) /
                    (Load(r->e + i) * vkmh + fd);
      Fab = p > zero ? shoe_total * mu : zero;
    }
    const Vd dr = Load(drive + i);
    Store(hold + i, Load(k.hold + i) + Rc + Fab);
    const Vm held = Vm{stuck[i], stuck[i + 1], stuck[i + 2], stuck[i + 3]} != 0;
    const Vd dir = vi > zero ? one : (vi < zero ? minus_one : (dr > zero ? one : minus_one));
    const Vd F = held ? zero : dr - dir * (Rp + Rc + Fab);
    Store(force + i, F);
    Store(accel + i, F * Load(k.inv_inertia + i));
    Store(propulsion_W + i, held ? zero : Rp * speed);
    Store(curving_W + i, held ? zero : Rc * speed);
    if constexpr (kBraking) Store(air_brake_W + i, held ? zero : Fab * speed);
  }
  return end;
}

}  // namespace

std::size_t VehiclesAvx2(const VehiclePointers& k, std::size_t n, const double* v, const double* drive,
                         const double* curving, const unsigned char* stuck, double* hold, double* force,
                         double* accel, double* propulsion_W, double* curving_W) {
  return Vehicles<false>(k, nullptr, n, v, drive, curving, stuck, nullptr, hold, force, accel, propulsion_W,
                         curving_W, nullptr);
}

std::size_t BrakingVehiclesAvx2(const VehiclePointers& k, const BrakePointers& r, std::size_t n, const double* v,
                                const double* drive, const double* curving, const unsigned char* stuck,
                                const double* p_cyl, double* hold, double* force, double* accel,
                                double* propulsion_W, double* curving_W, double* air_brake_W) {
  return Vehicles<true>(k, &r, n, v, drive, curving, stuck, p_cyl, hold, force, accel, propulsion_W, curving_W,
                        air_brake_W);
}

std::size_t TrackAvx2(const TrackPointers& r, std::size_t begin, std::size_t end, const double* x,
                      const std::size_t* hint, const double* coupler, const double* minus_weight, double* curving,
                      double* drive, double* brake_pressure) {
  constexpr std::size_t ps = kRoutePointDoubles, ts = kTrackDoubles;
  const std::size_t last = r.n_points - 1;
  const double* position = r.position;
  const double* grade = r.grade;
  const double* ratio = r.curving_ratio;
  for (std::size_t i = begin; i < end; i += kLanes) {
    const Vd xi = Load(x + i);
    const Vd d = Load(coupler + i - 1) - Load(coupler + i);
    Store(brake_pressure + i, Splat(0.0));
    // Route::TrackTable::Segment's test, x in [p_h, p_h+1) of the vehicle's hinted
    // segment h (h < last); a vehicle in its segment is on the route, so At() is
    // that segment's row. Most often the four vehicles share one segment (segments
    // are hundreds of metres, a group of four some 50 m): its row once for all four.
    const std::size_t h0 = hint[i];
    if (h0 < last && hint[i + 1] == h0 && hint[i + 2] == h0 && hint[i + 3] == h0 &&
        All((xi >= Splat(position[h0 * ps])) & (xi < Splat(position[(h0 + 1) * ps])))) {
      Store(curving + i, Splat(ratio[h0 * ts]));
      Store(drive + i, d + Load(minus_weight + i) * Splat(grade[h0 * ts]));  // GravityForce
      continue;
    }
    std::size_t h[kLanes], h1[kLanes];
    for (std::size_t k = 0; k < kLanes; ++k) {
      h[k] = hint[i + k];
      h1[k] = h[k] < last ? h[k] + 1 : h[k];  // in the table; the test fails there anyway
    }
    const Vd lo = {position[h[0] * ps], position[h[1] * ps], position[h[2] * ps], position[h[3] * ps]};
    const Vd hi = {position[h1[0] * ps], position[h1[1] * ps], position[h1[2] * ps], position[h1[3] * ps]};
    const Vm below_last = {h[0] < last, h[1] < last, h[2] < last, h[3] < last};
    if (!All((xi >= lo) & (xi < hi) & (below_last != 0))) return i;
    const Vd g = {grade[h[0] * ts], grade[h[1] * ts], grade[h[2] * ts], grade[h[3] * ts]};
    Store(curving + i, Vd{ratio[h[0] * ts], ratio[h[1] * ts], ratio[h[2] * ts], ratio[h[3] * ts]});
    Store(drive + i, d + Load(minus_weight + i) * g);  // GravityForce
  }
  return end;
}

const LoopTable kAvx2Loops = {&step_loops::AtRest,   &step_loops::Differences,
                              &step_loops::Stage1,   &step_loops::Stage2Rx,  &step_loops::ChainRhs,
                              &step_loops::Errors,   &step_loops::FilterRhs, &step_loops::Update,   &step_loops::Turns,     &step_loops::Envelopes,
                              &step_loops::AccelerationEnvelopes};

bool AnyOutOfBoundsAvx2(const double* x, const double* v, const double* accel, std::size_t n, double a_lim,
                        const double* force, std::size_t nc, double f_lim) {
  // counts rather than a flag, so that the compiler vectorises the loops
  const double inf = __builtin_inf();
  std::int64_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = (__builtin_fabs(x[i]) < inf) & (__builtin_fabs(v[i]) < inf) & (__builtin_fabs(accel[i]) <= a_lim);
    bad += ok ? 0 : 1;
  }
  for (std::size_t i = 0; i < nc; ++i) bad += __builtin_fabs(force[i]) <= f_lim ? 0 : 1;
  return bad != 0;
}

}  // namespace haulsim::kernel
