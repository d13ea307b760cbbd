// Statistics and sensitivity indices of a sweep, from /design and /results alone
// (docs/hdf5.md), so any file with the contract layout can be analysed.
//  * per output: mean, std, min, max, quantiles (p1, p5, p25, p50, p75, p95, p99,
//    linear interpolation), and the exceedance probability of each study limit with
//    a 95 % Wilson score interval;
//  * Saltelli designs: Sobol first-order indices (Saltelli et al. 2010 estimator) and
//    total indices (Jansen 1999), with bootstrap 95 % intervals over base rows; a base
//    row with any failed run is dropped whole (A, B and every AB_i) and counted;
//  * Morris designs: mu* and sigma of the elementary effects, with each parameter
//    scaled to [0, 1] by its range over the design;
//  * any design: Pearson and Spearman correlations and standardised regression
//    coefficients (SRC) of each output on each parameter: least squares on the
//    standardised design by a column-pivoting Householder QR (Eigen), NaN for every
//    parameter whose coefficient the design cannot identify (a constant parameter,
//    collinear parameters) rather than an arbitrary number.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace haulsim::sweep {

extern const double kQuantileLevels[7];

double Quantile(std::vector<double> v, double p);  // linear interpolation (type 7)
// 95 % Wilson score interval of k successes out of n.
void WilsonInterval(std::size_t k, std::size_t n, double* lo, double* hi);

struct SobolIndices {
  std::vector<double> S1, ST, S1_conf, ST_conf;  // per parameter
  std::size_t rows_used = 0, rows_dropped = 0;
};
// y: N (P + 2) values in the Saltelli order; ok: which runs are usable.
SobolIndices SaltelliSobol(const std::vector<double>& y, const std::vector<bool>& ok, int P,
                           int bootstrap = 500, std::uint64_t seed = 1);

struct MorrisIndices {
  std::vector<double> mu_star, sigma;
  std::size_t trajectories_used = 0, trajectories_dropped = 0;
};
// x: rows x P design values (rows = r (P + 1)); y: outputs.
// categorical[i]: parameter i is a category (the layout); its elementary effect is the
// unsigned change of y when it changes (its index order means nothing), and its
// sigma is NaN.
MorrisIndices MorrisEffects(const std::vector<double>& x, const std::vector<double>& y, const std::vector<bool>& ok,
                            int P, const std::vector<bool>& categorical = {});

double Pearson(const std::vector<double>& a, const std::vector<double>& b);
double Spearman(const std::vector<double>& a, const std::vector<double>& b);
// Standardised regression coefficients of y on the columns of x (rows x P): the least-
// squares coefficients of (y - mean) / sd on every (x_i - mean) / sd (population sd),
// from a column-pivoting Householder QR of that standardised design. Its numerical
// rank counts the pivots |R_kk| > tol |R_00|, tol = max(rows, P) eps kappa, where
// kappa >= 1 is the largest max|x_i| / sd(x_i) (how much centring magnifies the
// rounding of the inputs). A parameter's SRC is NaN when the design does not identify
// it: the parameter is constant, or its unit vector has a component above sqrt(eps)
// along the design's null space (it is collinear with others; every parameter of the
// dependence gets NaN, the rest keep their exact values). All are NaN when y is
// constant or there are no rows.
struct SrcFit {
  std::vector<double> beta;     // per parameter; NaN where not identifiable
  std::vector<bool> constant;   // per parameter: constant over the rows
  int rank = 0;                 // numerical rank of the standardised design
  bool constant_output = false;
};
SrcFit StandardisedRegression(const std::vector<double>& x, const std::vector<double>& y, int P);
std::vector<double> Src(const std::vector<double>& x, const std::vector<double>& y, int P);  // its beta

// --- for engineers' tables ---------------------------------------------------------
// The unit a quantity stored in `si_unit` is shown and written in, and its factor
// (shown = stored / factor): the unit of the first study limit on the output if it
// has one (limit_unit, as written: "kN", "g", "MJ"), else N -> kN, J -> kWh,
// m/s^2 -> g, Pa -> kPa, m/s -> km/h; m, s and anything else stay as stored.
struct DisplayUnit {
  std::string unit;
  double factor = 1.0;
};
DisplayUnit DisplayUnitFor(const std::string& si_unit, const std::string& limit_unit = "");

// The decimals (fixed notation) that give `spread` (a std or a range, > 0) three
// significant digits, so every value of a row printed with them shows the spread; at
// most 17 significant digits for a value of size `magnitude`. -1 when spread is not a
// positive finite number (then FormatRowValue falls back to 6 significant digits).
int DecimalsForSpread(double spread, double magnitude);
// v with `decimals` decimals, or %.6g when decimals < 0; "nan" for NaN.
std::string FormatRowValue(double v, int decimals);

// Whether the sample of n supports the p-quantile: n min(p, 1 - p) >= 1, i.e. at least
// one observation is expected beyond it on its far side (p1 and p99 need n >= 100,
// p5 and p95 n >= 20, p25 and p75 n >= 4, the median n >= 2). Outside it the type-7
// quantile is an interpolation between the extreme values.
bool QuantileSupported(double p, std::size_t n);

// Upper tail of the chi-square distribution with df degrees of freedom: P(X > x).
double ChiSquareSurvival(double x, double df);
// Kruskal-Wallis test of whether groups differ in location: H with the tie
// correction, df = groups - 1 (groups with no value do not count), p from the
// chi-square approximation. group[i] in [0, G) labels y[i]. NaN for H and p when
// fewer than two groups have values, or all values are tied.
struct KruskalWallisResult {
  double H = NAN, p_value = NAN;
  int df = 0;
  std::size_t n = 0;
};
KruskalWallisResult KruskalWallis(const std::vector<double>& y, const std::vector<int>& group);
// The correlation ratio eta^2 = between-group sum of squares / total sum of squares,
// in [0, 1]; NaN when y is constant or empty.
double EtaSquared(const std::vector<double>& y, const std::vector<int>& group);

struct StatsOptions {
  std::string csv_dir;  // if not empty: one CSV per table here
  bool print = true;    // print the tables to stdout
  bool write = false;   // store /statistics and /sensitivity in the file
};
// Computes the statistics of a sweep file from /design and /results. The file is
// opened read-only; only with write = true is it reopened to replace /statistics and
// /sensitivity. Returns the process exit code.
int ComputeStatistics(const std::string& path, const StatsOptions& options);
// As sweep and merge call it: writes the file, prints if `print`.
int ComputeStatistics(const std::string& path, const std::string& csv_dir, bool print);

}  // namespace haulsim::sweep
