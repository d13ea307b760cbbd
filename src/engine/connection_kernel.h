// The vectorised pass of the connection evaluation (connection_batch.h), compiled on
// its own for AVX2 (connection_kernel_avx2.cc) and called only on processors that
// have it. This header and that file include nothing with inline functions, so no
// AVX2 code can stand in for a baseline definition elsewhere in the program.
#pragma once

#include <cstddef>
#include <cstdint>

#include "engine/brake_phase.h"

namespace haulsim::kernel {

// One side of every connection (draft or buff): entry i is connection i.
struct SidePointers {
  const double *slack, *engagement, *travel, *preload, *ramp_slope, *span, *spring_travel, *exponent, *full,
      *limiting_stiffness, *tan_theta, *mu_kinetic, *mu_drop, *stribeck_velocity, *quadratic, *engagement_bound;
};

struct BatchPointers {
  SidePointers draft, buff;
  const double *weight_offset, *weight_scale, *band_top, *v0, *weight_slope, *table;
  const double* cubic;  // the cubic shape of the branch weight (ConnectionBatch)
  bool any_cubic;
};

// Eq. (1) of [Wu2014] on connections [0, n - n % 4), four at a time: F and, when
// dF_ddelta is not null, both partial derivatives. ex holds exp(-|v| / v_s) where the
// connection is out of its slack. Returns the count done; the caller evaluates the
// rest. The same operations in the same order as Connection() in draft_gear.cc.
std::size_t PassAvx2(const BatchPointers& b, std::size_t n, const double* delta, const double* rate,
                     const double* ex, double* F, double* dF_ddelta, double* dF_dvelocity);

// The exponents of the Stribeck term, -|v| / v_s on the side each connection loads,
// of connections [begin, end) (end - begin a multiple of 4): written to ex where the
// connection is out of its slack, with its index appended to engaged[*n_engaged..];
// 0 is written to ex elsewhere. The same operations as the scalar loop of
// EvaluateConnectionBatch (connection_batch.cc).
void StribeckArgumentsAvx2(const BatchPointers& b, std::size_t begin, std::size_t end, const double* delta,
                           const double* rate, double* ex, unsigned* engaged, std::size_t* n_engaged);

// exp of x[0..n) into y (n a multiple of 4), four lanes at a time, with the operations
// of glibc's exp in its FMA code (table: GlibcExpTable() of exp.h): the same number
// as glibc's exp to the bit where glibc runs that code. Lanes that glibc hands to
// its slow path (|x| >= 512, infinities, NaN) call exp itself. For processors with
// AVX2 and FMA (ExpVectorised()).
void ExpAvx2Fma(const std::uint64_t* table, const double* x, double* y, std::size_t n);

// StribeckArgumentsAvx2 followed by exp, four at a time (ExpAvx2Fma) on every lane:
// ex holds exp(-|v| / v_s) where the connection is out of its slack and 1 elsewhere
// (which the pass masks).
void StribeckExpAvx2(const BatchPointers& b, std::size_t begin, std::size_t end, const double* delta,
                     const double* rate, const std::uint64_t* table, double* ex);

// The first stage of an emergency application and the release's vent offset
// (AirBrakeCurves and kReleaseVentOffset_Pa of air_brake.h).
struct BrakeCurveConstants {
  double first_stage_Pa, first_stage_time_s, first_stage_rate_per_s, release_vent_offset_Pa;
};

// The automatic brake's cylinder pressures at t of vehicles [begin, end) (end - begin
// a multiple of 4), four at a time with exp as ExpAvx2Fma: p_cyl[i] becomes the larger
// of CylinderPressure() (air_brake.h) and p_cyl[i] (the independent brake's), with
// the operations of CylinderPressure and PhasePressure lane by lane. Returns the
// start of the first group with an emergency phase that has no kept first-stage end
// (the caller does that group one by one, then calls again), else end.
std::size_t CylinderPressuresAvx2(const CylinderState* cylinders, std::size_t begin, std::size_t end, double t,
                                  const BrakeCurveConstants& c, const std::uint64_t* table, double* p_cyl);

// The connection part of rosenbrock2's local error estimate (StepRos2 in
// integrator.cc) over connections [0, nc - nc % 4): the largest force error over
// tolerance (from the errors ex, ev) and rate error over tolerance (from ev_rate),
// folded into *err_f and *err_r. Lanes that
// need the scalar code (a connection that reached another region in the step, whose
// stiffness bound is computed there, and look-up-table gears) are flagged nonzero in
// `again`, and counted in *n_again (look-up-table lanes add nothing here). Max is exact in any order, so the
// result is the scalar loop's. Returns the count done.
std::size_t ConnectionErrorsAvx2(const BatchPointers& b, std::size_t nc, const double* x_start, const double* x,
                                 const double* spacing, const double* ex, const double* ev, const double* ev_rate,
                                 const double* K,
                                 const double* C, double inv_tol_f, double tol_v, double* again,
                                 std::size_t* n_again, double* err_f, double* err_r);

// The vehicles' arrays the resistance pass reads (TrainModel::vehicle_batch).
struct VehiclePointers {
  const double *mass, *davis_a, *davis_b, *davis_c, *hold, *inv_inertia;
};

// The resistances and net forces of vehicles [0, n - n % 4), the last pass of
// EvaluateForces (simulation.cc) for a train without air-brake forces: writes
// hold_N, force_N, accel and, per vehicle, the propulsion and curving powers
// (0 for a vehicle held at rest) for the caller to sum in order. The same operations
// in the same order as that pass. Returns the count done.
std::size_t VehiclesAvx2(const VehiclePointers& k, std::size_t n, const double* v, const double* drive,
                         const double* curving, const unsigned char* stuck, double* hold, double* force,
                         double* accel, double* propulsion_W, double* curving_W);

// The vehicles' brake rigging and shoe friction (BrakeForce, air_brake.cc), one array
// per constant (TrainModel::vehicle_batch).
struct BrakePointers {
  const double *piston_area, *rigging_ratio, *efficiency, *shoes, *a, *p, *b, *c, *d, *e;
};

// VehiclesAvx2 for a train with air-brake forces: p_cyl holds each vehicle's cylinder
// pressure (already the larger of the automatic and the independent brake), and the
// brake force BrakeForce(rigging, p_cyl, v) (0 where p_cyl is not > 0) joins the
// resistances; air_brake_W gets its power per vehicle. The same operations in the same
// order as the last pass of EvaluateForces. Returns the count done.
std::size_t BrakingVehiclesAvx2(const VehiclePointers& k, const BrakePointers& r, std::size_t n, const double* v,
                                const double* drive, const double* curving, const unsigned char* stuck,
                                const double* p_cyl, double* hold, double* force, double* accel,
                                double* propulsion_W, double* curving_W, double* air_brake_W);

// The route's tables as the track pass reads them (Route::TrackTable): the segment
// start positions of RoutePoint rows (kRoutePointDoubles doubles each), the grades
// and curving ratios of Route::Track rows (kTrackDoubles each); n_points rows.
constexpr std::size_t kRoutePointDoubles = 4, kTrackDoubles = 3;
struct TrackPointers {
  const double *position, *grade, *curving_ratio;
  std::size_t n_points;
};

// The first pass of EvaluateForces (simulation.cc) on interior vehicles
// [begin, end) (0 < begin, end < n, end - begin a multiple of 4), four at a time, as
// long as every vehicle of a group is still in the route segment its hint names:
// curving[i], drive[i] = coupler[i - 1] - coupler[i] + minus_weight[i] grade, and
// brake_pressure[i] = 0. Returns the start of the first group with a vehicle outside
// its hinted segment (which the caller does one by one, moving the hint), or end. The
// same operations as that pass.
std::size_t TrackAvx2(const TrackPointers& r, std::size_t begin, std::size_t end, const double* x,
                      const std::size_t* hint, const double* coupler, const double* minus_weight, double* curving,
                      double* drive, double* brake_pressure);

// The element-wise loops of step_loops.h (the rosenbrock2 step and the peak search),
// one table per instruction set: kBaselineLoops (connection_batch.cc) and
// kAvx2Loops (connection_kernel_avx2.cc, x86-64 builds only). Loops() in
// connection_batch.h picks one.
struct LoopTable {
  std::size_t (*at_rest)(std::size_t n, const double* v, const double* v_prev, double rest);
  void (*differences)(std::size_t nc, const double* x, const double* v, const double* spacing, double* delta,
                      double* rate);
  void (*stage1)(std::size_t n, double gh, double h, const double* x, const double* v, const double* k1v,
                 double* k1x, double* x1, double* v1);
  void (*stage2_rx)(std::size_t n, double a, const double* v1, const double* k1x, double* k2x);
  void (*chain_rhs)(std::size_t n, double gh, double a, const double* F, const double* M, const double* K,
                    const double* rx, const double* k1v, double* f, double* r);
  void (*errors)(std::size_t n, double h, double gh, double c, double w, const double* k1x, const double* k1v,
                 double* k2x, const double* k2v, double* ex, double* ev);
  void (*filter_rhs)(std::size_t n, double gh, const double* M, const double* K, const double* ex, const double* ev,
                     double* f, double* r);
  double (*update)(std::size_t n, double h, double b1, double b2, double gh_filter, double tol_v, double rel,
                   double v_near, double tol_near, const double* k1x, const double* k1v, const double* k2x,
                   const double* k2v, double* ex, const double* ev, double* ratio, double* x_start, double* x,
                   double* v);
  void (*turns)(std::size_t nc, const double* v_prev, const double* rate, double* flags);
  void (*envelopes)(std::size_t nc, const double* force, const double* defl, double* f_hi, double* f_lo,
                    double* d_hi, double* d_lo, double* f_prev, double* hi, double* lo);
  void (*acceleration_envelopes)(std::size_t n, const double* accel, double* a_env);
};
extern const LoopTable kBaselineLoops;
extern const LoopTable kAvx2Loops;

// The trip's divergence guard (TripLoop::Diverged in simulation.cc): true when any
// position or velocity is not finite, any |acceleration| exceeds a_lim or any
// |coupler force| exceeds f_lim (NaN fails every comparison).
bool AnyOutOfBoundsAvx2(const double* x, const double* v, const double* accel, std::size_t n, double a_lim,
                        const double* force, std::size_t nc, double f_lim);

}  // namespace haulsim::kernel
