#include "sweep/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <stdexcept>
#include <tuple>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>

#include <Eigen/Core>
#include <Eigen/QR>

#include "io/hdf5_file.h"
#include "io/study.h"
#include "sweep/failures.h"
#include "sweep/rng.h"

namespace haulsim::sweep {

const double kQuantileLevels[7] = {0.01, 0.05, 0.25, 0.50, 0.75, 0.95, 0.99};

double Quantile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1.0) * p;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

void WilsonInterval(std::size_t k, std::size_t n, double* lo, double* hi) {
  if (n == 0) {
    *lo = *hi = NAN;
    return;
  }
  const double z = 1.959963984540054, nn = static_cast<double>(n), ph = static_cast<double>(k) / nn;
  const double den = 1.0 + z * z / nn;
  const double c = (ph + z * z / (2 * nn)) / den;
  const double w = z * std::sqrt(ph * (1 - ph) / nn + z * z / (4 * nn * nn)) / den;
  *lo = std::max(0.0, c - w);
  *hi = std::min(1.0, c + w);
}

namespace {

double Mean(const std::vector<double>& v) { return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()); }

double Variance(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = Mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size());  // population variance, as SALib uses
}

// the estimators on a set of base rows
void SobolOnRows(const std::vector<double>& y, int P, const std::vector<std::size_t>& rows, std::vector<double>& S1,
                 std::vector<double>& ST) {
  const std::size_t stride = static_cast<std::size_t>(P) + 2;
  std::vector<double> ab;
  for (std::size_t j : rows) {
    ab.push_back(y[j * stride]);
    ab.push_back(y[j * stride + P + 1]);
  }
  const double V = Variance(ab);
  // the first-order estimator is centred on the mean of f_A and f_B: unbiased either
  // way, but without centring its variance grows with the square of the output's offset
  const double f0 = Mean(ab);
  S1.assign(P, NAN);
  ST.assign(P, NAN);
  if (!(V > 0.0)) return;
  for (int i = 0; i < P; ++i) {
    double s1 = 0.0, st = 0.0;
    for (std::size_t j : rows) {
      const double fA = y[j * stride] - f0, fB = y[j * stride + P + 1] - f0, fABi = y[j * stride + 1 + i] - f0;
      s1 += fB * (fABi - fA);             // Saltelli et al. (2010)
      st += 0.5 * (fA - fABi) * (fA - fABi);  // Jansen (1999)
    }
    S1[i] = s1 / static_cast<double>(rows.size()) / V;
    ST[i] = st / static_cast<double>(rows.size()) / V;
  }
}

std::vector<double> Ranks(const std::vector<double>& a) {
  std::vector<std::size_t> idx(a.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t i, std::size_t j) { return a[i] < a[j]; });
  std::vector<double> r(a.size());
  for (std::size_t k = 0; k < idx.size();) {
    std::size_t e = k;
    while (e + 1 < idx.size() && a[idx[e + 1]] == a[idx[k]]) ++e;
    for (std::size_t q = k; q <= e; ++q) r[idx[q]] = 0.5 * static_cast<double>(k + e);  // ties share the mean rank
    k = e + 1;
  }
  return r;
}

}  // namespace

SobolIndices SaltelliSobol(const std::vector<double>& y, const std::vector<bool>& ok, int P, int bootstrap,
                           std::uint64_t seed) {
  SobolIndices out;
  const std::size_t stride = static_cast<std::size_t>(P) + 2, N = y.size() / stride;
  std::vector<std::size_t> rows;
  for (std::size_t j = 0; j < N; ++j) {
    bool all = true;
    for (std::size_t k = 0; k < stride; ++k) all = all && ok[j * stride + k] && std::isfinite(y[j * stride + k]);
    if (all) rows.push_back(j);
  }
  out.rows_used = rows.size();
  out.rows_dropped = N - rows.size();
  SobolOnRows(y, P, rows, out.S1, out.ST);
  // bootstrap over base rows
  std::vector<std::vector<double>> b1(P), bt(P);
  std::vector<std::size_t> pick(rows.size());
  std::vector<double> s1, st;
  for (int b = 0; b < bootstrap && !rows.empty(); ++b) {
    CounterRng rng(seed, static_cast<std::uint64_t>(b), 0xB007);
    for (std::size_t& p : pick) p = rows[rng.Below(rows.size())];
    SobolOnRows(y, P, pick, s1, st);
    for (int i = 0; i < P; ++i) {
      if (std::isfinite(s1[i])) b1[i].push_back(s1[i]);
      if (std::isfinite(st[i])) bt[i].push_back(st[i]);
    }
  }
  out.S1_conf.assign(P, NAN);
  out.ST_conf.assign(P, NAN);
  for (int i = 0; i < P; ++i) {
    out.S1_conf[i] = 1.959963984540054 * std::sqrt(Variance(b1[i]) * static_cast<double>(b1[i].size()) /
                                                   std::max<double>(1.0, static_cast<double>(b1[i].size()) - 1.0));
    out.ST_conf[i] = 1.959963984540054 * std::sqrt(Variance(bt[i]) * static_cast<double>(bt[i].size()) /
                                                   std::max<double>(1.0, static_cast<double>(bt[i].size()) - 1.0));
  }
  return out;
}

MorrisIndices MorrisEffects(const std::vector<double>& x, const std::vector<double>& y, const std::vector<bool>& ok,
                            int P, const std::vector<bool>& categorical) {
  auto is_cat = [&](int i) { return static_cast<std::size_t>(i) < categorical.size() && categorical[static_cast<std::size_t>(i)]; };
  MorrisIndices out;
  const std::size_t rows = y.size(), stride = static_cast<std::size_t>(P) + 1, T = rows / stride;
  std::vector<double> lo(P, INFINITY), hi(P, -INFINITY);
  for (std::size_t r = 0; r < rows; ++r)
    for (int i = 0; i < P; ++i) {
      lo[i] = std::min(lo[i], x[r * P + i]);
      hi[i] = std::max(hi[i], x[r * P + i]);
    }
  std::vector<std::vector<double>> ee(P);
  for (std::size_t t = 0; t < T; ++t) {
    bool all = true;
    for (std::size_t k = 0; k < stride; ++k) all = all && ok[t * stride + k] && std::isfinite(y[t * stride + k]);
    if (!all) {
      ++out.trajectories_dropped;
      continue;
    }
    ++out.trajectories_used;
    for (std::size_t k = 0; k + 1 < stride; ++k) {
      const std::size_t r0 = t * stride + k, r1 = r0 + 1;
      for (int i = 0; i < P; ++i) {
        const double range = hi[i] - lo[i];
        const double d = range > 0 ? (x[r1 * P + i] - x[r0 * P + i]) / range : 0.0;
        if (d == 0.0) continue;
        // the coordinate this step moved; a category change counts as one step, unsigned
        ee[i].push_back(is_cat(i) ? std::abs(y[r1] - y[r0]) : (y[r1] - y[r0]) / d);
      }
    }
  }
  out.mu_star.assign(P, NAN);
  out.sigma.assign(P, NAN);
  for (int i = 0; i < P; ++i) {
    if (ee[i].empty()) continue;
    double a = 0.0;
    for (double e : ee[i]) a += std::abs(e);
    out.mu_star[i] = a / static_cast<double>(ee[i].size());
    if (!is_cat(i))
      out.sigma[i] = std::sqrt(Variance(ee[i]) * static_cast<double>(ee[i].size()) /
                               std::max<double>(1.0, static_cast<double>(ee[i].size()) - 1.0));
  }
  return out;
}

double Pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = Mean(a), mb = Mean(b);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : NAN;
}

double Spearman(const std::vector<double>& a, const std::vector<double>& b) { return Pearson(Ranks(a), Ranks(b)); }

SrcFit StandardisedRegression(const std::vector<double>& x, const std::vector<double>& y, int P) {
  // Least squares on standardised variables by a column-pivoting Householder QR of the
  // design Z itself: the normal equations Z'Z beta = Z'y would square its condition number.
  const double eps = std::numeric_limits<double>::epsilon();
  const std::size_t n = y.size();
  SrcFit fit;
  fit.beta.assign(P, NAN);
  fit.constant.assign(P, false);
  if (P <= 0 || n == 0) return fit;
  // A column (or y) is constant when its values differ by no more than their rounding:
  // its standardised values would be noise.
  auto constant = [&](double lo, double hi) { return hi - lo <= 4 * eps * std::max(std::abs(lo), std::abs(hi)); };
  std::vector<int> live;  // the non-constant parameters, the columns of Z
  std::vector<double> mx(P), sx(P);
  double kappa = 1.0;
  for (int i = 0; i < P; ++i) {
    std::vector<double> c(n);
    for (std::size_t r = 0; r < n; ++r) c[r] = x[r * P + i];
    const auto [lo, hi] = std::minmax_element(c.begin(), c.end());
    mx[i] = Mean(c);
    sx[i] = std::sqrt(Variance(c));
    if (constant(*lo, *hi) || !(sx[i] > 0)) {
      fit.constant[i] = true;
      continue;
    }
    live.push_back(i);
    kappa = std::max(kappa, std::max(std::abs(*lo), std::abs(*hi)) / sx[i]);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(live.size()), rows = static_cast<Eigen::Index>(n);
  if (m == 0) return fit;
  Eigen::MatrixXd Z(rows, m);
  for (Eigen::Index k = 0; k < m; ++k)
    for (Eigen::Index r = 0; r < rows; ++r) Z(r, k) = (x[r * P + live[k]] - mx[live[k]]) / sx[live[k]];
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Z.rows(), Z.cols());
  qr.setThreshold(static_cast<double>(std::max<Eigen::Index>(rows, P)) * eps * kappa);
  qr.compute(Z);
  const Eigen::Index r = qr.rank();
  fit.rank = static_cast<int>(r);
  const auto [ylo, yhi] = std::minmax_element(y.begin(), y.end());
  const double my = Mean(y), sy = std::sqrt(Variance(y));
  fit.constant_output = constant(*ylo, *yhi) || !(sy > 0);
  if (r == 0 || fit.constant_output) return fit;
  // Which coefficients the design identifies: those whose unit vector is orthogonal to
  // its null space. In pivoted order Z Pi = Q [R11 R12; 0 ~0], the null space is spanned
  // by [-R11^-1 R12; I]; orthonormalised, its row k is the component of e_k along it.
  const auto R11 = qr.matrixR().topLeftCorner(r, r).triangularView<Eigen::Upper>();
  std::vector<bool> identified(static_cast<std::size_t>(m), false);
  for (Eigen::Index k = 0; k < r; ++k) identified[static_cast<std::size_t>(k)] = true;
  if (r < m) {
    Eigen::MatrixXd K(m, m - r);
    K.topRows(r) = -(R11.solve(qr.matrixR().topRightCorner(r, m - r)));
    K.bottomRows(m - r).setIdentity();
    const Eigen::HouseholderQR<Eigen::MatrixXd> kq(K);
    const Eigen::MatrixXd basis = kq.householderQ() * Eigen::MatrixXd::Identity(m, m - r);
    for (Eigen::Index k = 0; k < r; ++k)
      identified[static_cast<std::size_t>(k)] = basis.row(k).norm() <= std::sqrt(eps);
  }
  // The basic solution (dependent columns at zero): its identified entries are those of
  // every least-squares solution.
  Eigen::VectorXd z(rows);
  for (Eigen::Index i = 0; i < rows; ++i) z(i) = (y[i] - my) / sy;
  const Eigen::VectorXd qtz = qr.householderQ().adjoint() * z;
  const Eigen::VectorXd b = R11.solve(qtz.head(r));
  for (Eigen::Index k = 0; k < r; ++k)
    if (identified[static_cast<std::size_t>(k)]) fit.beta[live[qr.colsPermutation().indices()(k)]] = b(k);
  return fit;
}

std::vector<double> Src(const std::vector<double>& x, const std::vector<double>& y, int P) {
  return StandardisedRegression(x, y, P).beta;
}

DisplayUnit DisplayUnitFor(const std::string& si_unit, const std::string& limit_unit) {
  double k = 1.0;
  if (!limit_unit.empty() && io::LimitUnitFactor(limit_unit, &k)) return {limit_unit, k};
  static const std::map<std::string, DisplayUnit> kDefault = {{"N", {"kN", 1e3}},
                                                              {"J", {"kWh", 3.6e6}},
                                                              {"m/s^2", {"g", 9.80665}},
                                                              {"Pa", {"kPa", 1e3}},
                                                              {"m/s", {"km/h", 1.0 / 3.6}}};
  const auto it = kDefault.find(si_unit);
  if (it != kDefault.end()) return it->second;
  return {si_unit.empty() ? "1" : si_unit, 1.0};
}

int DecimalsForSpread(double spread, double magnitude) {
  if (!(spread > 0) || !std::isfinite(spread)) return -1;
  int d = std::max(0, 2 - static_cast<int>(std::floor(std::log10(spread))));
  // at most 17 significant digits for the largest value: beyond, a double has none
  const int m = magnitude > 0 && std::isfinite(magnitude) ? static_cast<int>(std::floor(std::log10(magnitude))) + 1 : 1;
  if (m + d > 17) d = std::max(0, 17 - m);
  return d;
}

std::string FormatRowValue(double v, int decimals) {
  if (std::isnan(v)) return "nan";
  char b[64];
  if (decimals < 0)
    std::snprintf(b, sizeof b, "%.6g", v);
  else
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

bool QuantileSupported(double p, std::size_t n) {
  return static_cast<double>(n) * std::min(p, 1.0 - p) >= 1.0 - 1e-9;
}

namespace {

// Q(a, x), the regularised upper incomplete gamma function: a series for P = 1 - Q
// below x = a + 1, a continued fraction (modified Lentz) above.
double UpperGammaQ(double a, double x) {
  if (!(x > 0)) return 1.0;
  const double lead = std::exp(-x + a * std::log(x) - std::lgamma(a));
  const double eps = 1e-16, tiny = 1e-300;
  if (x < a + 1.0) {
    double ap = a, term = 1.0 / a, sum = term;
    for (int n = 0; n < 10000; ++n) {
      ap += 1.0;
      term *= x / ap;
      sum += term;
      if (std::abs(term) < std::abs(sum) * eps) break;
    }
    return std::max(0.0, 1.0 - sum * lead);
  }
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < eps) break;
  }
  return lead * h;
}

}  // namespace

double ChiSquareSurvival(double x, double df) {
  if (std::isnan(x) || !(df > 0)) return NAN;
  return UpperGammaQ(0.5 * df, 0.5 * x);
}

KruskalWallisResult KruskalWallis(const std::vector<double>& y, const std::vector<int>& group) {
  KruskalWallisResult out;
  std::vector<double> v;
  std::vector<int> g;
  int G = 0;
  for (std::size_t i = 0; i < y.size(); ++i)
    if (group[i] >= 0 && std::isfinite(y[i])) {
      v.push_back(y[i]);
      g.push_back(group[i]);
      G = std::max(G, group[i] + 1);
    }
  const std::size_t n = v.size();
  out.n = n;
  std::vector<double> rank_sum(static_cast<std::size_t>(G), 0.0), count(static_cast<std::size_t>(G), 0.0);
  const std::vector<double> r = Ranks(v);  // 0-based mean ranks
  for (std::size_t i = 0; i < n; ++i) {
    rank_sum[static_cast<std::size_t>(g[i])] += r[i] + 1.0;
    count[static_cast<std::size_t>(g[i])] += 1.0;
  }
  int groups = 0;
  double s = 0.0;
  for (int k = 0; k < G; ++k)
    if (count[static_cast<std::size_t>(k)] > 0) {
      ++groups;
      s += rank_sum[static_cast<std::size_t>(k)] * rank_sum[static_cast<std::size_t>(k)] / count[static_cast<std::size_t>(k)];
    }
  out.df = std::max(0, groups - 1);
  if (groups < 2) return out;
  // tie correction 1 - sum(t^3 - t) / (n^3 - n) over the groups of tied values
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  double ties = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && sorted[j] == sorted[i]) ++j;
    const double t = static_cast<double>(j - i);
    ties += t * t * t - t;
    i = j;
  }
  const double N = static_cast<double>(n);
  const double correction = 1.0 - ties / (N * N * N - N);
  if (!(correction > 0)) return out;  // every value tied
  out.H = (12.0 / (N * (N + 1.0)) * s - 3.0 * (N + 1.0)) / correction;
  out.H = std::max(0.0, out.H);
  out.p_value = ChiSquareSurvival(out.H, out.df);
  return out;
}

double EtaSquared(const std::vector<double>& y, const std::vector<int>& group) {
  std::vector<double> sum, count;
  double total = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (group[i] < 0 || !std::isfinite(y[i])) continue;
    const std::size_t k = static_cast<std::size_t>(group[i]);
    if (k >= sum.size()) {
      sum.resize(k + 1, 0.0);
      count.resize(k + 1, 0.0);
    }
    sum[k] += y[i];
    count[k] += 1.0;
    total += y[i];
    ++n;
  }
  if (n == 0) return NAN;
  const double m = total / static_cast<double>(n);
  double sst = 0.0, ssb = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i)
    if (group[i] >= 0 && std::isfinite(y[i])) sst += (y[i] - m) * (y[i] - m);
  for (std::size_t k = 0; k < sum.size(); ++k)
    if (count[k] > 0) ssb += count[k] * (sum[k] / count[k] - m) * (sum[k] / count[k] - m);
  if (!(sst > 0)) return NAN;
  return std::clamp(ssb / sst, 0.0, 1.0);
}

namespace {

// "max_buff_force <= 2250 kN" -> name, bound as written, unit
struct Limit {
  std::string text, unit;
  double bound_si = 0;
};
std::vector<Limit> LimitsOn(const std::vector<std::string>& limits, const std::string& output) {
  std::vector<Limit> out;
  for (const std::string& l : limits) {
    std::istringstream is(l);
    std::string name, op, unit;
    double b = 0;
    is >> name >> op >> b >> unit;
    if (name != output) continue;
    double k = 1.0;
    if (io::LimitUnitFactor(unit, &k)) b *= k;
    out.push_back({l, unit, b});
  }
  return out;
}

struct Table {
  std::string name;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> notes = {};  // printed under the table, not in its CSV
};

std::string Fixed(double v, int decimals) { return FormatRowValue(v, decimals); }
std::string Sig(double v, int digits) {
  if (std::isnan(v)) return "nan";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

void PrintTable(std::ostream& os, const Table& t) {
  os << "\n" << t.name << "\n";
  std::vector<std::size_t> w(t.header.size(), 0);
  for (std::size_t c = 0; c < t.header.size(); ++c) w[c] = t.header[c].size();
  for (const auto& r : t.rows)
    for (std::size_t c = 0; c < r.size(); ++c) w[c] = std::max(w[c], r[c].size());
  // text columns (the first ones, and any that hold no number) left, numbers right
  auto numeric = [&](std::size_t c) {
    for (const auto& r : t.rows) {
      if (c >= r.size() || r[c] == "-" || r[c] == "nan") continue;
      char* end = nullptr;
      std::strtod(r[c].c_str(), &end);
      if (end == r[c].c_str() || *end != '\0') return false;
    }
    return true;
  };
  std::vector<bool> right(t.header.size());
  for (std::size_t c = 0; c < t.header.size(); ++c) right[c] = numeric(c);
  auto line = [&](const std::vector<std::string>& r) {
    std::string s;
    for (std::size_t c = 0; c < r.size(); ++c) {
      const std::string pad(w[c] - r[c].size(), ' ');
      s += "  " + (right[c] ? pad + r[c] : r[c] + pad);
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    os << s << "\n";
  };
  line(t.header);
  for (const auto& r : t.rows) line(r);
  for (const std::string& n : t.notes) os << "  note: " << n << "\n";
}

void WriteCsv(const std::string& dir, const Table& t) {
  const std::string path = dir + "/" + t.name + ".csv";
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  auto line = [&](const std::vector<std::string>& r) {
    for (std::size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << r[c];
    out << "\n";
  };
  line(t.header);
  for (const auto& r : t.rows) line(r);
}

// What the statistics store, recorded while computing and applied to the file only on
// request: the computation never needs the file open for writing.
class Pending {
 public:
  void Scalar(const std::string& p, double v, const std::string& u) {
    ops_.push_back([=](io::H5File& f) { f.WriteScalar(p, v, u); });
  }
  void Int(const std::string& p, std::int64_t v, const std::string& u) {
    ops_.push_back([=](io::H5File& f) { f.WriteScalarInt(p, v, u); });
  }
  void Vector(const std::string& p, const std::vector<double>& v, const std::string& u) {
    ops_.push_back([=](io::H5File& f) { f.WriteVector(p, v, u); });
  }
  void Matrix(const std::string& p, std::size_t r, std::size_t c, const std::vector<double>& v, const std::string& u) {
    ops_.push_back([=](io::H5File& f) { f.WriteMatrix(p, r, c, v, u); });
  }
  void Attr(const std::string& o, const std::string& n, const std::string& v) {
    ops_.push_back([=](io::H5File& f) { f.SetAttr(o, n, v); });
  }
  void Attr(const std::string& o, const std::string& n, double v) {
    ops_.push_back([=](io::H5File& f) { f.SetAttr(o, n, v); });
  }
  void Attrs(const std::string& o, const std::string& n, const std::vector<std::string>& v) {
    ops_.push_back([=](io::H5File& f) { f.SetAttrStrings(o, n, v); });
  }
  void Apply(io::H5File& f) const {
    for (const auto& op : ops_) op(f);
  }

 private:
  std::vector<std::function<void(io::H5File&)>> ops_;
};

double SampleStd(const std::vector<double>& v) {
  return std::sqrt(Variance(v) * static_cast<double>(v.size()) / std::max<double>(1.0, static_cast<double>(v.size()) - 1.0));
}

const char* kLevelsText = "0.01 0.05 0.25 0.50 0.75 0.95 0.99";
const char* kQuantileNames[7] = {"p1", "p5", "p25", "p50", "p75", "p95", "p99"};
const char* kQuantileRule =
    "NaN where the sample does not support the quantile: n min(p, 1 - p) < 1 (p1 and p99 need n >= 100, p5 and p95 "
    "n >= 20, p25 and p75 n >= 4, p50 n >= 2)";

// A categorical design column: the consist layout (/design/layout). Its column holds
// the 0-based index of the layout in the study's `values`.
struct Categorical {
  bool present = false;  // /design/layout exists
  int column = -1;       // its /design/values column, -1 if none
  std::vector<std::string> levels;  // in the study's order
  std::vector<int> level;           // per run, -1 if unknown
};

Categorical ReadCategorical(const io::H5File& f, const std::vector<double>& design, std::size_t N, int P,
                            const std::vector<std::string>& names) {
  Categorical c;
  if (!f.Exists("/design/layout") || P == 0) return c;
  const std::vector<std::string> lay = f.ReadStrings("/design/layout");
  c.present = true;
  if (lay.size() != N) throw std::runtime_error("/design/layout has " + std::to_string(lay.size()) + " entries for " + std::to_string(N) + " runs");
  const std::vector<std::string> param = f.ReadAttrStrings("/design/layout", "parameter");
  c.levels = f.ReadAttrStrings("/design/layout", "values");
  if (!param.empty())
    for (int p = 0; p < P && p < static_cast<int>(names.size()); ++p)
      if (names[static_cast<std::size_t>(p)] == param[0]) c.column = p;
  // files without the attributes: the column whose values are whole indices that
  // map one-to-one onto the layout strings
  for (int p = 0; p < P && c.column < 0; ++p) {
    std::map<long long, std::string> to;
    std::map<std::string, long long> from;
    bool fits = true;
    for (std::size_t r = 0; r < N && fits; ++r) {
      const double x = design[r * P + p];
      if (!(x >= 0) || x != std::floor(x) || x > 1e6) {
        fits = false;
        break;
      }
      const auto k = static_cast<long long>(x);
      const auto [it, fresh] = to.emplace(k, lay[r]);
      const auto [jt, fresh2] = from.emplace(lay[r], k);
      fits = (fresh || it->second == lay[r]) && (fresh2 || jt->second == k);
    }
    if (fits) {
      c.column = p;
      if (c.levels.empty()) {
        const long long top = to.empty() ? -1 : to.rbegin()->first;
        for (long long k = 0; k <= top; ++k) c.levels.push_back(to.count(k) ? to[k] : "(index " + std::to_string(k) + ")");
      }
    }
  }
  // (a /design/layout with no design column: categories in the order first seen)
  // the study's order: a run's level is its layout's position in `values`
  c.level.assign(N, -1);
  for (std::size_t r = 0; r < N; ++r) {
    const auto it = std::find(c.levels.begin(), c.levels.end(), lay[r]);
    if (it == c.levels.end()) {
      c.levels.push_back(lay[r]);
      c.level[r] = static_cast<int>(c.levels.size()) - 1;
    } else {
      c.level[r] = static_cast<int>(it - c.levels.begin());
    }
  }
  return c;
}

std::string UnitsAttr(const io::H5File& f, const std::string& ds) {
  try {
    return f.ReadAttrString(ds, "units");
  } catch (const std::exception&) {
    return "1";
  }
}

}  // namespace

int ComputeStatistics(const std::string& path, const std::string& csv_dir, bool print) {
  StatsOptions o;
  o.csv_dir = csv_dir;
  o.print = print;
  o.write = true;
  return ComputeStatistics(path, o);
}

int ComputeStatistics(const std::string& path, const StatsOptions& opt) {
  const bool print = opt.print;
  // --- read everything, read-only ---------------------------------------------------
  std::vector<double> design, status;
  std::vector<std::uint64_t> shape;
  std::vector<std::string> names, outputs, limits, messages, si_units;
  std::string method;
  std::vector<std::vector<double>> Y;
  Categorical cat;
  std::size_t N = 0;
  int P = 0;
  {
    io::H5File f(path, io::H5File::Mode::kRead);
    for (const char* need : {"/design/values", "/runs/status", "/results"})
      if (!f.Exists(need))
        throw std::runtime_error(std::string("not a sweep file: it has no ") + need +
                                 " (stats reads /design/values, /runs/status and /results/<output>, docs/study.md)");
    design = f.ReadVector("/design/values");
    shape = f.Shape("/design/values");
    N = shape.empty() ? 0 : shape[0];
    P = shape.size() > 1 ? static_cast<int>(shape[1]) : 0;
    names = f.ReadAttrStrings("/design/values", "names");
    method = f.ReadAttrString("/design", "method");
    status = f.ReadVector("/runs/status");
    if (status.size() != N)
      throw std::runtime_error("/runs/status has " + std::to_string(status.size()) + " entries for the " +
                               std::to_string(N) + " rows of /design/values");
    std::vector<std::uint64_t> failed_runs;
    for (std::size_t i = 0; i < status.size(); ++i)
      if (status[i] < 0) failed_runs.push_back(i);
    if (print && f.Exists("/runs/message")) messages = f.ReadStringsAt("/runs/message", failed_runs);
    outputs = f.List("/results");
    limits = f.ReadAttrStrings("/results", "limits");
    for (const std::string& o : outputs) {
      Y.push_back(f.ReadVector("/results/" + o));
      if (Y.back().size() != N)
        throw std::runtime_error("/results/" + o + " has " + std::to_string(Y.back().size()) + " entries for " +
                                 std::to_string(N) + " runs");
      si_units.push_back(UnitsAttr(f, "/results/" + o));
    }
    cat = ReadCategorical(f, design, N, P, names);
  }
  auto name_of = [&](int p) { return p < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(p)] : std::to_string(p); };
  std::vector<bool> ok(N);
  std::size_t n_done = 0, n_failed = 0;
  for (std::size_t i = 0; i < N; ++i) {
    ok[i] = status[i] > 0;
    n_done += ok[i];
    n_failed += status[i] < 0;
  }
  std::vector<DisplayUnit> du;
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const auto lims = LimitsOn(limits, outputs[o]);
    du.push_back(DisplayUnitFor(si_units[o], lims.empty() ? "" : lims[0].unit));
  }

  Pending w;
  std::vector<Table> tables;
  // --- per output -------------------------------------------------------------------
  Table stats{"statistics", {"output", "units", "n", "mean", "std", "min", "p1", "p5", "p25", "p50", "p75", "p95", "p99", "max"}, {}};
  Table exceed{"exceedance", {"limit", "n", "exceeding", "probability", "ci95_low", "ci95_high"}, {}};
  std::vector<int> decimals(outputs.size(), -1);
  std::vector<std::string> unsupported_levels;
  std::size_t min_n = std::numeric_limits<std::size_t>::max();
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    std::vector<double> v;
    for (std::size_t i = 0; i < N; ++i)
      if (ok[i] && std::isfinite(Y[o][i])) v.push_back(Y[o][i] / du[o].factor);
    min_n = std::min(min_n, v.size());
    const std::string g = "/statistics/" + outputs[o], u = du[o].unit;
    const double mean = Mean(v), sd = SampleStd(v);
    const double mn = v.empty() ? NAN : *std::min_element(v.begin(), v.end());
    const double mx = v.empty() ? NAN : *std::max_element(v.begin(), v.end());
    const int d = DecimalsForSpread(sd > 0 ? sd : mx - mn, std::max(std::abs(mn), std::abs(mx)));
    decimals[o] = d;
    std::vector<double> q;
    for (double p : kQuantileLevels) q.push_back(QuantileSupported(p, v.size()) ? Quantile(v, p) : NAN);
    w.Scalar(g + "/mean", mean, u);
    w.Scalar(g + "/std", sd, u);
    w.Scalar(g + "/min", mn, u);
    w.Scalar(g + "/max", mx, u);
    w.Vector(g + "/quantiles", q, u);
    w.Attr(g + "/quantiles", "levels", kLevelsText);
    w.Attr(g + "/quantiles", "rule", kQuantileRule);
    w.Int(g + "/n", static_cast<std::int64_t>(v.size()), "1");
    std::vector<std::string> row{outputs[o], u, std::to_string(v.size()), Fixed(mean, d), Fixed(sd, d), Fixed(mn, d)};
    for (double x : q) row.push_back(std::isnan(x) && !v.empty() ? "-" : Fixed(x, d));
    row.push_back(Fixed(mx, d));
    stats.rows.push_back(row);
    // exceedance of each limit on this output
    std::vector<double> pe, lo_v, hi_v;
    std::vector<std::string> lim_text;
    for (const Limit& l : LimitsOn(limits, outputs[o])) {
      std::size_t k = 0;
      for (double x : v) k += x * du[o].factor > l.bound_si;
      double lo, hi;
      WilsonInterval(k, v.size(), &lo, &hi);
      pe.push_back(v.empty() ? NAN : static_cast<double>(k) / static_cast<double>(v.size()));
      lo_v.push_back(lo);
      hi_v.push_back(hi);
      lim_text.push_back(l.text);
      exceed.rows.push_back({l.text, std::to_string(v.size()), std::to_string(k), Fixed(pe.back(), 4), Fixed(lo, 4), Fixed(hi, 4)});
    }
    if (!lim_text.empty()) {
      w.Vector(g + "/exceedance", pe, "1");
      w.Attrs(g + "/exceedance", "limits", lim_text);
      w.Vector(g + "/exceedance_ci_low", lo_v, "1");
      w.Vector(g + "/exceedance_ci_high", hi_v, "1");
    }
  }
  if (!outputs.empty()) {
    std::string left;
    for (int k = 0; k < 7; ++k)
      if (!QuantileSupported(kQuantileLevels[k], min_n)) left += std::string(left.empty() ? "" : ", ") + kQuantileNames[k];
    if (!left.empty())
      stats.notes.push_back(left + " not shown (-) where n is too small: a p-quantile needs n min(p, 1 - p) >= 1 "
                                   "(p1/p99: n >= 100, p5/p95: n >= 20, p25/p75: n >= 4); stored as NaN");
    stats.notes.push_back("each row in its units column, with the decimals that give its std three significant digits");
  }
  tables.push_back(stats);

  // --- a categorical parameter: per category, and whether the categories differ --------
  Table by_cat{"statistics_by_layout", {"output", "units", "layout", "n", "mean", "std", "min", "p5", "p50", "p95", "max"}, {}};
  Table cat_test{"categorical", {"output", "parameter", "groups", "n", "kruskal_wallis_H", "df", "p_value", "eta_squared"}, {}};
  if (cat.present) {
    const std::size_t L = cat.levels.size();
    std::vector<double> H(outputs.size()), pv(outputs.size()), df(outputs.size()), eta(outputs.size());
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      std::vector<std::vector<double>> per(L);
      std::vector<double> yy;
      std::vector<int> gg;
      for (std::size_t i = 0; i < N; ++i)
        if (ok[i] && std::isfinite(Y[o][i]) && cat.level[i] >= 0) {
          per[static_cast<std::size_t>(cat.level[i])].push_back(Y[o][i] / du[o].factor);
          yy.push_back(Y[o][i] / du[o].factor);
          gg.push_back(cat.level[i]);
        }
      // the decimals of the row: the finest any category's spread (or the whole's) needs
      int d = decimals[o];
      for (const auto& v : per) {
        const int dk = DecimalsForSpread(SampleStd(v), v.empty() ? 0 : std::max(std::abs(*std::min_element(v.begin(), v.end())),
                                                                          std::abs(*std::max_element(v.begin(), v.end()))));
        d = std::max(d, dk);
      }
      std::vector<double> mean, sd, mn, mx, n, q;
      for (std::size_t k = 0; k < L; ++k) {
        const auto& v = per[k];
        n.push_back(static_cast<double>(v.size()));
        mean.push_back(Mean(v));
        sd.push_back(SampleStd(v));
        mn.push_back(v.empty() ? NAN : *std::min_element(v.begin(), v.end()));
        mx.push_back(v.empty() ? NAN : *std::max_element(v.begin(), v.end()));
        for (double p : kQuantileLevels) q.push_back(QuantileSupported(p, v.size()) ? Quantile(v, p) : NAN);
        auto qs = [&](double p) { return QuantileSupported(p, v.size()) ? Fixed(Quantile(v, p), d) : std::string("-"); };
        by_cat.rows.push_back({outputs[o], du[o].unit, cat.levels[k], std::to_string(v.size()), Fixed(mean.back(), d),
                               Fixed(sd.back(), d), Fixed(mn.back(), d), qs(0.05), qs(0.5), qs(0.95), Fixed(mx.back(), d)});
      }
      const std::string g = "/statistics/" + outputs[o] + "/by_layout", u = du[o].unit;
      w.Vector(g + "/n", n, "1");
      w.Vector(g + "/mean", mean, u);
      w.Vector(g + "/std", sd, u);
      w.Vector(g + "/min", mn, u);
      w.Vector(g + "/max", mx, u);
      w.Matrix(g + "/quantiles", L, 7, q, u);
      w.Attrs(g + "/mean", "layouts", cat.levels);
      w.Attrs(g + "/quantiles", "layouts", cat.levels);
      w.Attr(g + "/quantiles", "levels", kLevelsText);
      w.Attr(g + "/quantiles", "rule", kQuantileRule);
      const auto lims = LimitsOn(limits, outputs[o]);
      if (!lims.empty()) {
        std::vector<double> pe;  // layouts x limits
        std::vector<std::string> texts;
        for (const Limit& l : lims) texts.push_back(l.text);
        for (std::size_t k = 0; k < L; ++k)
          for (const Limit& l : lims) {
            std::size_t e = 0;
            for (double x : per[k]) e += x * du[o].factor > l.bound_si;
            pe.push_back(per[k].empty() ? NAN : static_cast<double>(e) / static_cast<double>(per[k].size()));
          }
        w.Matrix(g + "/exceedance", L, lims.size(), pe, "1");
        w.Attrs(g + "/exceedance", "layouts", cat.levels);
        w.Attrs(g + "/exceedance", "limits", texts);
      }
      const KruskalWallisResult kw = KruskalWallis(yy, gg);
      H[o] = kw.H;
      pv[o] = kw.p_value;
      df[o] = kw.df;
      eta[o] = EtaSquared(yy, gg);
      std::size_t groups = 0;
      for (const auto& v : per) groups += !v.empty();
      cat_test.rows.push_back({outputs[o], cat.column >= 0 ? name_of(cat.column) : "layout", std::to_string(groups), std::to_string(kw.n),
                               Fixed(kw.H, 2), std::to_string(kw.df), Sig(kw.p_value, 3), Fixed(eta[o], 3)});
    }
    const std::string cat_name = cat.column >= 0 ? name_of(cat.column) : "layout";
    const std::vector<std::string> col{cat_name};
    for (auto [name, v, u] : {std::tuple<const char*, std::vector<double>*, const char*>{"kruskal_wallis_H", &H, "1"},
                              {"df", &df, "1"}, {"p_value", &pv, "1"}, {"eta_squared", &eta, "1"}}) {
      const std::string ds = std::string("/sensitivity/categorical/") + name;
      w.Matrix(ds, outputs.size(), 1, *v, u);
      w.Attrs(ds, "rows", outputs);
      w.Attrs(ds, "columns", col);
    }
    cat_test.notes.push_back("Kruskal-Wallis H (tie-corrected) tests whether the " + cat_name +
                             "s differ; p from chi-square with df = groups - 1. eta_squared: the share of the "
                             "output's variance between " + cat_name + "s");
    tables.push_back(by_cat);
    tables.push_back(cat_test);
  }
  tables.push_back(exceed);

  // --- correlation measures, numeric parameters only -----------------------------------
  Table corr{"correlation", {"output", "parameter", "pearson", "spearman", "src"}, {}};
  {
    std::vector<int> numeric;
    for (int p = 0; p < P; ++p)
      if (p != cat.column) numeric.push_back(p);
    const int Pn = static_cast<int>(numeric.size());
    std::vector<double> pear, spear, src;
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      std::vector<std::size_t> use;
      for (std::size_t i = 0; i < N; ++i)
        if (ok[i] && std::isfinite(Y[o][i]) && (!cat.present || cat.level[i] >= 0)) use.push_back(i);
      // the regression: the numeric parameters, and the categories as indicator columns
      // (all but the first present), so that the SRCs are net of the category
      std::vector<int> dummies;
      if (cat.present) {
        std::vector<bool> present(cat.levels.size(), false);
        for (std::size_t i : use) present[static_cast<std::size_t>(cat.level[i])] = true;
        bool first = true;
        for (std::size_t k = 0; k < present.size(); ++k)
          if (present[k]) {
            if (!first) dummies.push_back(static_cast<int>(k));
            first = false;
          }
      }
      const int Q = Pn + static_cast<int>(dummies.size());
      std::vector<double> y, x;
      for (std::size_t i : use) {
        y.push_back(Y[o][i]);
        for (int p : numeric) x.push_back(design[i * P + p]);
        for (int k : dummies) x.push_back(cat.level[i] == k ? 1.0 : 0.0);
      }
      std::vector<double> b(static_cast<std::size_t>(Q), NAN);
      if (Pn > 0 && use.size() > static_cast<std::size_t>(Q)) {
        const SrcFit fit = StandardisedRegression(x, y, Q);
        b = fit.beta;
        std::string constant, collinear;
        for (int j = 0; j < Pn; ++j)
          if (std::isnan(b[j])) (fit.constant[j] ? constant : collinear) += (std::string(", ") + name_of(numeric[j]));
        if (fit.constant_output) {
          corr.notes.push_back("src of " + outputs[o] + " is nan: the output is constant over the done runs");
        } else {
          if (!constant.empty())
            corr.notes.push_back("src of " + outputs[o] + " is nan for " + constant.substr(2) + ": constant over the done runs");
          if (!collinear.empty())
            corr.notes.push_back("src of " + outputs[o] + " is nan for " + collinear.substr(2) +
                                 ": collinear parameters (the standardised design has rank " + std::to_string(fit.rank) +
                                 " of " + std::to_string(Q) + "), so their coefficients are not identifiable");
        }
      } else if (Pn > 0) {
        corr.notes.push_back("src of " + outputs[o] + " is nan: " + std::to_string(use.size()) + " done run(s) for " +
                             std::to_string(Q) + " regression column(s); the regression needs more runs than columns");
      }
      for (int p = 0; p < P; ++p) {
        if (p == cat.column) {
          pear.push_back(NAN);
          spear.push_back(NAN);
          src.push_back(NAN);
          continue;
        }
        const int j = static_cast<int>(std::find(numeric.begin(), numeric.end(), p) - numeric.begin());
        std::vector<double> c;
        for (std::size_t i : use) c.push_back(design[i * P + p]);
        pear.push_back(Pearson(c, y));
        spear.push_back(Spearman(c, y));
        src.push_back(b[static_cast<std::size_t>(j)]);
        corr.rows.push_back({outputs[o], name_of(p), Fixed(pear.back(), 3), Fixed(spear.back(), 3), Fixed(src.back(), 3)});
      }
    }
    if (cat.column >= 0)
      corr.notes.push_back(name_of(cat.column) + " is categorical: no correlation (its order in the study is arbitrary); "
                           "see the categorical table. The SRCs are net of it: the regression has one indicator "
                           "column per " + name_of(cat.column) + " but the first");
    std::vector<std::string> categorical;
    if (cat.column >= 0) categorical.push_back(name_of(cat.column));
    for (auto [name, v] : {std::pair<const char*, std::vector<double>*>{"pearson", &pear}, {"spearman", &spear}, {"src", &src}}) {
      const std::string ds = std::string("/sensitivity/correlation/") + name;
      w.Matrix(ds, outputs.size(), static_cast<std::size_t>(P), *v, "1");
      w.Attrs(ds, "rows", outputs);
      w.Attrs(ds, "columns", names);
      w.Attrs(ds, "categorical", categorical);
    }
  }
  tables.push_back(corr);
  std::vector<std::string> sens_notes;
  if (method == "saltelli") {
    Table sob{"sobol", {"output", "parameter", "S1", "S1_conf", "ST", "ST_conf"}, {}};
    std::vector<double> S1, ST, S1c, STc;
    std::size_t dropped = 0, used = 0;
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      const SobolIndices s = SaltelliSobol(Y[o], ok, P);
      dropped = std::max(dropped, s.rows_dropped);
      used = s.rows_used;
      for (int p = 0; p < P; ++p) {
        S1.push_back(s.S1[p]);
        ST.push_back(s.ST[p]);
        S1c.push_back(s.S1_conf[p]);
        STc.push_back(s.ST_conf[p]);
        sob.rows.push_back({outputs[o], name_of(p), Fixed(s.S1[p], 3), Fixed(s.S1_conf[p], 3), Fixed(s.ST[p], 3),
                            Fixed(s.ST_conf[p], 3)});
      }
    }
    for (auto [name, v] : {std::pair<const char*, std::vector<double>*>{"S1", &S1}, {"ST", &ST}, {"S1_conf", &S1c},
                           {"ST_conf", &STc}}) {
      w.Matrix(std::string("/sensitivity/sobol/") + name, outputs.size(), P, *v, "1");
      w.Attrs(std::string("/sensitivity/sobol/") + name, "rows", outputs);
      w.Attrs(std::string("/sensitivity/sobol/") + name, "columns", names);
    }
    w.Attr("/sensitivity/sobol", "base_rows_used", static_cast<double>(used));
    w.Attr("/sensitivity/sobol", "base_rows_dropped", static_cast<double>(dropped));
    if (dropped) sob.notes.push_back("dropped " + std::to_string(dropped) + " base row(s) with a failed run (A, B and every AB_i of each)");
    tables.push_back(sob);
  }
  if (method == "morris") {
    Table mor{"morris", {"output", "units", "parameter", "mu_star", "sigma"}, {}};
    std::vector<double> mu, sg;
    std::vector<std::string> row_units;
    std::size_t dropped = 0;
    std::vector<bool> is_cat(static_cast<std::size_t>(P), false);
    if (cat.column >= 0) is_cat[static_cast<std::size_t>(cat.column)] = true;
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      std::vector<double> yo(N);
      for (std::size_t i = 0; i < N; ++i) yo[i] = Y[o][i] / du[o].factor;
      const MorrisIndices m = MorrisEffects(design, yo, ok, P, is_cat);
      dropped = std::max(dropped, m.trajectories_dropped);
      row_units.push_back(du[o].unit);
      for (int p = 0; p < P; ++p) {
        mu.push_back(m.mu_star[p]);
        sg.push_back(m.sigma[p]);
        mor.rows.push_back({outputs[o], du[o].unit, name_of(p), Sig(m.mu_star[p], 4), Sig(m.sigma[p], 4)});
      }
    }
    w.Matrix("/sensitivity/morris/mu_star", outputs.size(), P, mu, "(the row's units, attribute row_units, per parameter range)");
    w.Matrix("/sensitivity/morris/sigma", outputs.size(), P, sg, "(the row's units, attribute row_units, per parameter range)");
    for (const char* name : {"/sensitivity/morris/mu_star", "/sensitivity/morris/sigma"}) {
      w.Attrs(name, "rows", outputs);
      w.Attrs(name, "columns", names);
      w.Attrs(name, "row_units", row_units);
    }
    w.Attr("/sensitivity/morris", "trajectories_dropped", static_cast<double>(dropped));
    mor.notes.push_back("mu* and sigma in the units column per parameter range");
    if (cat.column >= 0)
      mor.notes.push_back(name_of(cat.column) + " is categorical: its mu* is the mean |change of the output| when the "
                          "category changes, and its sigma is nan (a sign would depend on the order of the categories)");
    tables.push_back(mor);
  }

  // --- store, print, CSV ----------------------------------------------------------------
  if (opt.write) {
    io::H5File f(path, io::H5File::Mode::kReadWrite);
    f.Remove("/statistics");
    f.Remove("/sensitivity");
    w.Apply(f);
    f.Flush();
  }
  if (print) {
    std::cout << path << ": " << N << " runs (" << method << "), " << n_done << " done, " << n_failed << " failed\n";
    std::cout << FailureReport(TallyRuns(status, messages), N);
    for (const Table& t : tables) PrintTable(std::cout, t);
    if (!opt.write) std::cout << "\n(" << path << " not modified; `haulsim stats --write` stores /statistics and /sensitivity)\n";
  }
  if (!opt.csv_dir.empty()) {
    std::filesystem::create_directories(opt.csv_dir);
    for (const Table& t : tables) WriteCsv(opt.csv_dir, t);
  }
  return 0;
}

}  // namespace haulsim::sweep
