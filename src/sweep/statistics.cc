#include "sweep/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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
                            int P) {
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
        if (d != 0.0) ee[i].push_back((y[r1] - y[r0]) / d);  // the coordinate this step moved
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

namespace {

// The study limits on one output, as (text, bound in SI).
std::vector<std::pair<std::string, double>> LimitsOn(const std::vector<std::string>& limits, const std::string& output) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& l : limits) {
    std::istringstream is(l);
    std::string name, op, unit;
    double b = 0;
    is >> name >> op >> b >> unit;
    if (name != output) continue;
    double k = 1.0;
    if (io::LimitUnitFactor(unit, &k)) b *= k;
    out.emplace_back(l, b);
  }
  return out;
}

struct Table {
  std::string name;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> notes = {};  // printed under the table, not in its CSV
};

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void PrintTable(std::ostream& os, const Table& t) {
  os << "\n" << t.name << "\n";
  std::vector<std::size_t> w(t.header.size(), 0);
  for (std::size_t c = 0; c < t.header.size(); ++c) w[c] = t.header[c].size();
  for (const auto& r : t.rows)
    for (std::size_t c = 0; c < r.size(); ++c) w[c] = std::max(w[c], r[c].size());
  auto line = [&](const std::vector<std::string>& r) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      os << (c ? "  " : "  ") << r[c] << std::string(w[c] - r[c].size(), ' ');
    }
    os << "\n";
  };
  line(t.header);
  for (const auto& r : t.rows) line(r);
  for (const std::string& n : t.notes) os << "  note: " << n << "\n";
}

void WriteCsv(const std::string& dir, const Table& t) {
  std::ofstream out(dir + "/" + t.name + ".csv");
  auto line = [&](const std::vector<std::string>& r) {
    for (std::size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << r[c];
    out << "\n";
  };
  line(t.header);
  for (const auto& r : t.rows) line(r);
}

}  // namespace

int ComputeStatistics(const std::string& path, const std::string& csv_dir, bool print) {
  io::H5File f(path, io::H5File::Mode::kReadWrite);
  const std::vector<double> design = f.ReadVector("/design/values");
  const std::vector<std::uint64_t> shape = f.Shape("/design/values");
  const std::size_t N = shape.empty() ? 0 : shape[0];
  const int P = shape.size() > 1 ? static_cast<int>(shape[1]) : 0;
  const std::vector<std::string> names = f.ReadAttrStrings("/design/values", "names");
  const std::string method = f.ReadAttrString("/design", "method");
  const std::vector<double> status = f.ReadVector("/runs/status");
  // the reasons of failed runs (files written by other tools may have none)
  std::vector<std::uint64_t> failed_runs;
  for (std::size_t i = 0; i < status.size(); ++i)
    if (status[i] < 0) failed_runs.push_back(i);
  const std::vector<std::string> messages = print && f.Exists("/runs/message")
                                                ? f.ReadStringsAt("/runs/message", failed_runs)
                                                : std::vector<std::string>{};
  std::vector<std::string> outputs;
  for (const std::string& o : f.List("/results")) outputs.push_back(o);
  const std::vector<std::string> limits = f.ReadAttrStrings("/results", "limits");
  std::vector<bool> ok(N);
  std::size_t n_done = 0, n_failed = 0;
  for (std::size_t i = 0; i < N; ++i) {
    ok[i] = status[i] > 0;
    n_done += ok[i];
    n_failed += status[i] < 0;
  }
  std::vector<std::vector<double>> Y;
  for (const std::string& o : outputs) Y.push_back(f.ReadVector("/results/" + o));

  f.Remove("/statistics");
  f.Remove("/sensitivity");
  Table layout_table;
  bool have_layout_table = false;
  Table stats{"statistics", {"output", "n", "mean", "std", "min", "p1", "p5", "p25", "p50", "p75", "p95", "p99", "max"}, {}};
  Table exceed{"exceedance", {"limit", "n", "exceeding", "probability", "ci95_low", "ci95_high"}, {}};
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    std::vector<double> v;
    for (std::size_t i = 0; i < N; ++i)
      if (ok[i] && std::isfinite(Y[o][i])) v.push_back(Y[o][i]);
    const std::string g = "/statistics/" + outputs[o];
    const double mean = Mean(v), sd = std::sqrt(Variance(v) * static_cast<double>(v.size()) /
                                                std::max<double>(1.0, static_cast<double>(v.size()) - 1.0));
    const double mn = v.empty() ? NAN : *std::min_element(v.begin(), v.end());
    const double mx = v.empty() ? NAN : *std::max_element(v.begin(), v.end());
    std::vector<double> q;
    for (double p : kQuantileLevels) q.push_back(Quantile(v, p));
    const std::string u = "(as /results/" + outputs[o] + ")";
    f.WriteScalar(g + "/mean", mean, u);
    f.WriteScalar(g + "/std", sd, u);
    f.WriteScalar(g + "/min", mn, u);
    f.WriteScalar(g + "/max", mx, u);
    f.WriteVector(g + "/quantiles", q, u);
    f.SetAttr(g + "/quantiles", "levels", "0.01 0.05 0.25 0.50 0.75 0.95 0.99");
    f.WriteScalarInt(g + "/n", static_cast<std::int64_t>(v.size()), "1");
    std::vector<std::string> row{outputs[o], std::to_string(v.size()), Num(mean), Num(sd), Num(mn)};
    for (double x : q) row.push_back(Num(x));
    row.push_back(Num(mx));
    stats.rows.push_back(row);
    // exceedance of each limit on this output: "name <= value unit" stored with the SI bound
    std::vector<double> pe, lo_v, hi_v;
    std::vector<std::string> lim_text;
    for (const auto& [l, b] : LimitsOn(limits, outputs[o])) {
      std::size_t k = 0;
      for (double x : v) k += x > b;
      double lo, hi;
      WilsonInterval(k, v.size(), &lo, &hi);
      pe.push_back(v.empty() ? NAN : static_cast<double>(k) / static_cast<double>(v.size()));
      lo_v.push_back(lo);
      hi_v.push_back(hi);
      lim_text.push_back(l);
      exceed.rows.push_back({l, std::to_string(v.size()), std::to_string(k), Num(pe.back()), Num(lo), Num(hi)});
    }
    if (!lim_text.empty()) {
      f.WriteVector(g + "/exceedance", pe, "1");
      f.SetAttrStrings(g + "/exceedance", "limits", lim_text);
      f.WriteVector(g + "/exceedance_ci_low", lo_v, "1");
      f.WriteVector(g + "/exceedance_ci_high", hi_v, "1");
    }
  }
  // a categorical layout: the same statistics per layout
  if (f.Exists("/design/layout")) {
    const std::vector<std::string> lay = f.ReadStrings("/design/layout");
    std::vector<std::string> names_l;
    for (const std::string& l : lay)
      if (std::find(names_l.begin(), names_l.end(), l) == names_l.end()) names_l.push_back(l);
    Table bl{"statistics_by_layout", {"output", "layout", "n", "mean", "std", "min", "p5", "p50", "p95", "max"}, {}};
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      std::vector<double> mean, sd, mn, mx, n, q;
      for (const std::string& L : names_l) {
        std::vector<double> v;
        for (std::size_t i = 0; i < N; ++i)
          if (ok[i] && lay[i] == L && std::isfinite(Y[o][i])) v.push_back(Y[o][i]);
        n.push_back(static_cast<double>(v.size()));
        mean.push_back(Mean(v));
        sd.push_back(std::sqrt(Variance(v) * static_cast<double>(v.size()) /
                               std::max<double>(1.0, static_cast<double>(v.size()) - 1.0)));
        mn.push_back(v.empty() ? NAN : *std::min_element(v.begin(), v.end()));
        mx.push_back(v.empty() ? NAN : *std::max_element(v.begin(), v.end()));
        for (double p : kQuantileLevels) q.push_back(Quantile(v, p));
        bl.rows.push_back({outputs[o], L, std::to_string(v.size()), Num(mean.back()), Num(sd.back()), Num(mn.back()),
                           Num(Quantile(v, 0.05)), Num(Quantile(v, 0.5)), Num(Quantile(v, 0.95)), Num(mx.back())});
      }
      const std::string g = "/statistics/" + outputs[o] + "/by_layout";
      const std::string u = "(as /results/" + outputs[o] + ")";
      f.WriteVector(g + "/n", n, "1");
      f.WriteVector(g + "/mean", mean, u);
      f.WriteVector(g + "/std", sd, u);
      f.WriteVector(g + "/min", mn, u);
      f.WriteVector(g + "/max", mx, u);
      f.WriteMatrix(g + "/quantiles", names_l.size(), 7, q, u);
      f.SetAttrStrings(g + "/mean", "layouts", names_l);
      f.SetAttrStrings(g + "/quantiles", "layouts", names_l);
      f.SetAttr(g + "/quantiles", "levels", "0.01 0.05 0.25 0.50 0.75 0.95 0.99");
      const auto lims = LimitsOn(limits, outputs[o]);
      if (!lims.empty()) {
        std::vector<double> pe;  // layouts x limits
        std::vector<std::string> texts;
        for (const auto& [text, b] : lims) texts.push_back(text);
        for (const std::string& L : names_l) {
          for (const auto& [text, b] : lims) {
            std::size_t k = 0, m = 0;
            for (std::size_t i = 0; i < N; ++i)
              if (ok[i] && lay[i] == L && std::isfinite(Y[o][i])) {
                ++m;
                k += Y[o][i] > b;
              }
            pe.push_back(m ? static_cast<double>(k) / static_cast<double>(m) : NAN);
          }
        }
        f.WriteMatrix(g + "/exceedance", names_l.size(), lims.size(), pe, "1");
        f.SetAttrStrings(g + "/exceedance", "layouts", names_l);
        f.SetAttrStrings(g + "/exceedance", "limits", texts);
      }
    }
    layout_table = bl;
    have_layout_table = true;
  }

  // correlation measures, any design
  Table corr{"correlation", {"output", "parameter", "pearson", "spearman", "src"}, {}};
  {
    std::vector<double> pear, spear, src;
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      std::vector<std::size_t> use;
      for (std::size_t i = 0; i < N; ++i)
        if (ok[i] && std::isfinite(Y[o][i])) use.push_back(i);
      std::vector<double> y, x;
      for (std::size_t i : use) {
        y.push_back(Y[o][i]);
        for (int p = 0; p < P; ++p) x.push_back(design[i * P + p]);
      }
      auto name_of = [&](int p) { return p < static_cast<int>(names.size()) ? names[p] : std::to_string(p); };
      std::vector<double> b(P, NAN);
      if (use.size() > static_cast<std::size_t>(P)) {
        const SrcFit fit = StandardisedRegression(x, y, P);
        b = fit.beta;
        // say why a coefficient is NaN rather than leave a bare "nan" in the table
        std::string constant, collinear;
        for (int p = 0; p < P; ++p)
          if (std::isnan(b[p])) (fit.constant[p] ? constant : collinear) += (std::string(", ") + name_of(p));
        if (fit.constant_output) {
          corr.notes.push_back("src of " + outputs[o] + " is nan: the output is constant over the done runs");
        } else {
          if (!constant.empty())
            corr.notes.push_back("src of " + outputs[o] + " is nan for " + constant.substr(2) +
                                 ": constant over the done runs");
          if (!collinear.empty())
            corr.notes.push_back("src of " + outputs[o] + " is nan for " + collinear.substr(2) +
                                 ": collinear parameters (the standardised design has rank " +
                                 std::to_string(fit.rank) + " of " + std::to_string(P) +
                                 "), so their coefficients are not identifiable");
        }
      } else if (P > 0) {
        corr.notes.push_back("src of " + outputs[o] + " is nan: " + std::to_string(use.size()) + " done run(s) for " +
                             std::to_string(P) + " parameter(s); the regression needs more runs than parameters");
      }
      for (int p = 0; p < P; ++p) {
        std::vector<double> c;
        for (std::size_t i : use) c.push_back(design[i * P + p]);
        pear.push_back(Pearson(c, y));
        spear.push_back(Spearman(c, y));
        src.push_back(b[p]);
        corr.rows.push_back({outputs[o], name_of(p), Num(pear.back()), Num(spear.back()), Num(src.back())});
      }
    }
    for (auto [name, v] : {std::pair<const char*, std::vector<double>*>{"pearson", &pear}, {"spearman", &spear},
                           {"src", &src}}) {
      f.WriteMatrix(std::string("/sensitivity/correlation/") + name, outputs.size(), P, *v, "1");
      f.SetAttrStrings(std::string("/sensitivity/correlation/") + name, "rows", outputs);
      f.SetAttrStrings(std::string("/sensitivity/correlation/") + name, "columns", names);
    }
  }
  std::vector<Table> tables{stats, exceed, corr};
  if (have_layout_table) tables.insert(tables.begin() + 1, layout_table);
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
        sob.rows.push_back({outputs[o], names[p], Num(s.S1[p]), Num(s.S1_conf[p]), Num(s.ST[p]), Num(s.ST_conf[p])});
      }
    }
    for (auto [name, v] : {std::pair<const char*, std::vector<double>*>{"S1", &S1}, {"ST", &ST}, {"S1_conf", &S1c},
                           {"ST_conf", &STc}}) {
      f.WriteMatrix(std::string("/sensitivity/sobol/") + name, outputs.size(), P, *v, "1");
      f.SetAttrStrings(std::string("/sensitivity/sobol/") + name, "rows", outputs);
      f.SetAttrStrings(std::string("/sensitivity/sobol/") + name, "columns", names);
    }
    f.SetAttr("/sensitivity/sobol", "base_rows_used", static_cast<double>(used));
    f.SetAttr("/sensitivity/sobol", "base_rows_dropped", static_cast<double>(dropped));
    if (print && dropped)
      std::cout << "sobol: dropped " << dropped << " base row(s) with a failed run (A, B and every AB_i of each)\n";
    tables.push_back(sob);
  }
  if (method == "morris") {
    Table mor{"morris", {"output", "parameter", "mu_star", "sigma"}, {}};
    std::vector<double> mu, sg;
    std::size_t dropped = 0;
    for (std::size_t o = 0; o < outputs.size(); ++o) {
      const MorrisIndices m = MorrisEffects(design, Y[o], ok, P);
      dropped = std::max(dropped, m.trajectories_dropped);
      for (int p = 0; p < P; ++p) {
        mu.push_back(m.mu_star[p]);
        sg.push_back(m.sigma[p]);
        mor.rows.push_back({outputs[o], names[p], Num(m.mu_star[p]), Num(m.sigma[p])});
      }
    }
    f.WriteMatrix("/sensitivity/morris/mu_star", outputs.size(), P, mu, "(output units per parameter range)");
    f.WriteMatrix("/sensitivity/morris/sigma", outputs.size(), P, sg, "(output units per parameter range)");
    for (const char* name : {"/sensitivity/morris/mu_star", "/sensitivity/morris/sigma"}) {
      f.SetAttrStrings(name, "rows", outputs);
      f.SetAttrStrings(name, "columns", names);
    }
    f.SetAttr("/sensitivity/morris", "trajectories_dropped", static_cast<double>(dropped));
    tables.push_back(mor);
  }
  f.Flush();
  if (print) {
    std::cout << path << ": " << N << " runs (" << method << "), " << n_done << " done, " << n_failed << " failed\n";
    std::cout << FailureReport(TallyRuns(status, messages), N);
    for (const Table& t : tables) PrintTable(std::cout, t);
  }
  if (!csv_dir.empty()) {
    std::filesystem::create_directories(csv_dir);
    for (const Table& t : tables) WriteCsv(csv_dir, t);
  }
  return 0;
}

}  // namespace haulsim::sweep
