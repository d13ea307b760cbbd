// Statistics and sensitivity indices against known answers (src/sweep/statistics.cc).
#include "sweep/statistics.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "io/hdf5_file.h"
#include "sweep/design.h"

namespace haulsim::sweep {
namespace {

namespace fs = std::filesystem;

// A contract-layout file for a function of P inputs on a design in [lo, hi]^P.
template <class F>
std::string ContractFile(const std::string& name, DesignMethod method, int N, int P, double lo, double hi, F f) {
  DesignSpec s;
  s.method = method;
  s.samples = N;
  s.seed = 11;
  const Design d = BuildDesign(s, P);
  std::vector<double> x(d.u.size()), y(d.rows());
  for (std::size_t i = 0; i < d.u.size(); ++i) x[i] = lo + (hi - lo) * d.u[i];
  for (std::size_t r = 0; r < d.rows(); ++r) y[r] = f(&x[r * P]);
  const std::string path = (fs::temp_directory_path() / ("haulsim_stats_" + name + ".h5")).string();
  io::H5File file(path, io::H5File::Mode::kCreate);
  file.WriteMatrix("/design/values", d.rows(), P, x, "1");
  std::vector<std::string> names;
  for (int p = 0; p < P; ++p) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "x%d", p + 1);
    names.emplace_back(buf);
  }
  file.SetAttrStrings("/design/values", "names", names);
  file.SetAttr("/design", "method", DesignMethodName(method));
  file.WriteVectorInt("/runs/status", std::vector<std::int64_t>(d.rows(), 1), "1");
  file.WriteVector("/results/y", y, "1");
  file.SetAttrStrings("/results", "limits", {"y <= 10"});  // limits name outputs; this one has no unit
  return path;
}

std::vector<double> Read(const std::string& path, const std::string& ds) {
  io::H5File f(path, io::H5File::Mode::kRead);
  return f.ReadVector(ds);
}

TEST(Sobol, IshigamiIndicesWithinTheirConfidenceIntervals) {
  // Ishigami, a = 7, b = 0.1, x ~ U(-pi, pi)^3: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437)
  const double a = 7.0, b = 0.1, pi = 3.14159265358979323846;
  const double V = a * a / 8 + b * std::pow(pi, 4) / 5 + b * b * std::pow(pi, 8) / 18 + 0.5;
  const double V1 = 0.5 * std::pow(1 + b * std::pow(pi, 4) / 5, 2), V2 = a * a / 8;
  const double V13 = b * b * std::pow(pi, 8) * (1.0 / 18 - 1.0 / 50);
  const double S1[3] = {V1 / V, V2 / V, 0.0}, ST[3] = {(V1 + V13) / V, V2 / V, V13 / V};
  const std::string path = ContractFile("ishigami", DesignMethod::kSaltelli, 4096, 3, -pi, pi, [&](const double* x) {
    return std::sin(x[0]) + a * std::sin(x[1]) * std::sin(x[1]) + b * std::pow(x[2], 4) * std::sin(x[0]);
  });
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto s1 = Read(path, "/sensitivity/sobol/S1"), st = Read(path, "/sensitivity/sobol/ST");
  const auto s1c = Read(path, "/sensitivity/sobol/S1_conf"), stc = Read(path, "/sensitivity/sobol/ST_conf");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s1[i], S1[i], s1c[i]) << "S1 of x" << i + 1;
    EXPECT_NEAR(st[i], ST[i], stc[i]) << "ST of x" << i + 1;
    EXPECT_LT(s1c[i], 0.1);  // the intervals are informative at this N
    EXPECT_LT(stc[i], 0.1);
  }
  fs::remove(path);
}

TEST(Sobol, GFunctionIndicesWithinTheirConfidenceIntervals) {
  // Sobol g-function, a = (0, 1, 4.5, 9): V_i = 1 / (3 (1 + a_i)^2)
  const double av[4] = {0.0, 1.0, 4.5, 9.0};
  double Vi[4], prod = 1.0;
  for (int i = 0; i < 4; ++i) {
    Vi[i] = 1.0 / (3.0 * (1 + av[i]) * (1 + av[i]));
    prod *= 1 + Vi[i];
  }
  const double V = prod - 1;
  const std::string path = ContractFile("gfun", DesignMethod::kSaltelli, 4096, 4, 0.0, 1.0, [&](const double* x) {
    double g = 1.0;
    for (int i = 0; i < 4; ++i) g *= (std::abs(4 * x[i] - 2) + av[i]) / (1 + av[i]);
    return g;
  });
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto s1 = Read(path, "/sensitivity/sobol/S1"), st = Read(path, "/sensitivity/sobol/ST");
  const auto s1c = Read(path, "/sensitivity/sobol/S1_conf"), stc = Read(path, "/sensitivity/sobol/ST_conf");
  for (int i = 0; i < 4; ++i) {
    const double st_true = Vi[i] * prod / (1 + Vi[i]) / V;
    EXPECT_NEAR(s1[i], Vi[i] / V, s1c[i]) << "S1 of x" << i + 1;
    EXPECT_NEAR(st[i], st_true, stc[i]) << "ST of x" << i + 1;
  }
  fs::remove(path);
}

TEST(Sobol, FirstOrderIndexDoesNotDependOnTheOutputOffset) {
  // y = 700 + 5 x2 (a large offset, like a stopping distance): S1 = (0, 1), ST = (0, 1)
  const std::string path = ContractFile("offset", DesignMethod::kSaltelli, 1024, 2, 0.0, 1.0,
                                        [](const double* x) { return 700.0 + 5.0 * x[1]; });
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto s1 = Read(path, "/sensitivity/sobol/S1"), st = Read(path, "/sensitivity/sobol/ST");
  EXPECT_NEAR(s1[0], 0.0, 0.02);
  EXPECT_NEAR(s1[1], 1.0, 0.02);
  EXPECT_NEAR(st[1], 1.0, 0.02);
  fs::remove(path);
}

TEST(Sobol, FailedRunsDropWholeBaseRows) {
  const int P = 2;
  std::vector<double> y(8 * (P + 2));
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(static_cast<double>(i));
  std::vector<bool> ok(y.size(), true);
  ok[1 * (P + 2) + 2] = false;  // an AB run of base row 1
  ok[5 * (P + 2) + 0] = false;  // the A run of base row 5
  const SobolIndices s = SaltelliSobol(y, ok, P, 10);
  EXPECT_EQ(s.rows_dropped, 2u);
  EXPECT_EQ(s.rows_used, 6u);
}

TEST(Statistics, QuantilesAndExceedanceOnKnownData) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 50.5);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 1.0), 100.0);
  EXPECT_NEAR(Quantile(v, 0.95), 95.05, 1e-12);
  double lo, hi;
  WilsonInterval(0, 64, &lo, &hi);  // z^2 / (n + z^2)
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 3.841458820694124 / (64 + 3.841458820694124), 1e-12);
  WilsonInterval(50, 100, &lo, &hi);
  EXPECT_NEAR(0.5 * (lo + hi), 0.5, 1e-12);
  EXPECT_NEAR(hi - lo, 2 * 1.959963984540054 * std::sqrt(0.25 / 100 + 3.8414588 / 40000) / (1 + 3.8414588 / 100), 1e-6);
  // exceedance in a contract file: y = x1 on a grid of 0..1 -> P(y > 0.75)
  const std::string path = ContractFile("exceed", DesignMethod::kMonteCarlo, 1000, 1, 0.0, 20.0,
                                        [](const double* x) { return x[0]; });
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto pe = Read(path, "/statistics/y/exceedance");
  ASSERT_EQ(pe.size(), 1u);
  EXPECT_NEAR(pe[0], 0.5, 0.05);  // y ~ U(0, 20): P(y > 10) = 1/2
  const auto q = Read(path, "/statistics/y/quantiles");
  EXPECT_NEAR(q[3], 10.0, 1.0);
  fs::remove(path);
}

TEST(Statistics, PerLayoutStatisticsAndExceedance) {
  // layout A: y = x, layout B: y = x + 100, x ~ U(0, 20) on 400 runs
  const std::string path = (fs::temp_directory_path() / "haulsim_stats_layout.h5").string();
  {
    const std::size_t n = 400;
    std::vector<double> x(n), y(n);
    std::vector<std::string> lay(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = 20.0 * (static_cast<double>(i / 2) + 0.5) / (n / 2);
      lay[i].assign(1, i % 2 ? 'B' : 'A');
      y[i] = x[i] + (i % 2 ? 100.0 : 0.0);
    }
    io::H5File f(path, io::H5File::Mode::kCreate);
    f.WriteMatrix("/design/values", n, 1, x, "1");
    f.SetAttrStrings("/design/values", "names", {"x"});
    f.SetAttr("/design", "method", "monte_carlo");
    f.WriteStrings("/design/layout", lay, "1");
    f.WriteVectorInt("/runs/status", std::vector<std::int64_t>(n, 1), "1");
    f.WriteVector("/results/y", y, "1");
    f.SetAttrStrings("/results", "limits", {"y <= 110"});
  }
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto mean = Read(path, "/statistics/y/by_layout/mean");
  const auto pe = Read(path, "/statistics/y/by_layout/exceedance");
  ASSERT_EQ(mean.size(), 2u);
  EXPECT_NEAR(mean[0], 10.0, 1e-9);   // layout A (first seen)
  EXPECT_NEAR(mean[1], 110.0, 1e-9);  // layout B
  ASSERT_EQ(pe.size(), 2u);
  EXPECT_DOUBLE_EQ(pe[0], 0.0);         // A never exceeds 110
  EXPECT_NEAR(pe[1], 0.5, 1e-9);        // B exceeds for x > 10: half the runs
  EXPECT_NEAR(Read(path, "/statistics/y/exceedance")[0], 0.25, 1e-9);
  fs::remove(path);
}

TEST(Morris, MuStarRanksALinearModel) {
  // y = 10 x1 + x2 + 0 x3 on [0, 1]^3: mu* = (10, 1, 0), sigma = 0
  const std::string path = ContractFile("morris", DesignMethod::kMorris, 20, 3, 0.0, 1.0,
                                        [](const double* x) { return 10 * x[0] + x[1]; });
  ASSERT_EQ(ComputeStatistics(path, "", false), 0);
  const auto mu = Read(path, "/sensitivity/morris/mu_star"), sg = Read(path, "/sensitivity/morris/sigma");
  EXPECT_NEAR(mu[0], 10.0, 1e-9);
  EXPECT_NEAR(mu[1], 1.0, 1e-9);
  EXPECT_NEAR(mu[2], 0.0, 1e-9);
  for (double s : sg) EXPECT_NEAR(s, 0.0, 1e-9);
  fs::remove(path);
}

TEST(Correlation, PearsonSpearmanAndSrcOfALinearModel) {
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    const double a = i, b = (i * 7) % 50;
    x.push_back(a);
    x.push_back(b);
    y.push_back(2 * a + 0.5 * b);
  }
  std::vector<double> c0, c1;
  for (int i = 0; i < 50; ++i) {
    c0.push_back(x[2 * i]);
    c1.push_back(x[2 * i + 1]);
  }
  EXPECT_GT(Pearson(c0, y), 0.9);
  EXPECT_NEAR(Spearman(c0, c0), 1.0, 1e-12);
  const std::vector<double> src = Src(x, y, 2);
  // standardised: beta_i = b_i sd(x_i) / sd(y)
  EXPECT_GT(src[0], src[1]);
  EXPECT_NEAR(src[0] * src[0] + src[1] * src[1] + 2 * src[0] * src[1] * Pearson(c0, c1), 1.0, 1e-9);
}

// Deterministic, well-spread inputs in [-0.5, 0.5): fractional parts of i times an irrational.
double Frac(int i, double alpha) { return std::fmod(i * alpha, 1.0) - 0.5; }

// The population standard deviation, accumulated in long double.
double Sd(const std::vector<double>& x, int P, int col) {
  const std::size_t n = x.size() / P;
  long double m = 0, s = 0;
  for (std::size_t r = 0; r < n; ++r) m += x[r * P + col];
  m /= static_cast<long double>(n);
  for (std::size_t r = 0; r < n; ++r) s += (x[r * P + col] - m) * (x[r * P + col] - m);
  return static_cast<double>(std::sqrt(s / static_cast<long double>(n)));
}

// y = sum c_j x_j exactly, so the SRCs are known: c_j sd(x_j) / sd(y).
std::vector<double> Combine(const std::vector<double>& x, int P, const std::vector<double>& c) {
  std::vector<double> y(x.size() / P, 0.0);
  for (std::size_t r = 0; r < y.size(); ++r)
    for (int j = 0; j < P; ++j) y[r] += c[j] * x[r * P + j];
  return y;
}

TEST(Correlation, SrcOfStronglyCorrelatedInputsToRoundingNotToConditionSquared) {
  // x2 = rho x1 + sqrt(1 - rho^2) e: cond(Z) ~ sqrt(2 / (1 - |rho|)), cond(Z'Z) its square. At
  // 1 - |rho| = 1e-10, cond(Z'Z) ~ 2e10, so normal equations keep ~6 digits; the QR keeps ~11.
  for (double rho : {0.9999, -0.9999, 1 - 1e-10, -(1 - 1e-10)}) {
    const int n = 1000, P = 2;
    std::vector<double> x;
    for (int i = 0; i < n; ++i) {
      const double u = Frac(i, 0.6180339887498949), e = Frac(i, 0.4142135623730951);
      x.push_back(50.0 + 10.0 * u);
      x.push_back(50.0 + 10.0 * (rho * u + std::sqrt(1 - rho * rho) * e));
    }
    const std::vector<double> c{2.0, -1.0};
    const std::vector<double> y = Combine(x, P, c);
    const double sy = Sd(y, 1, 0);
    const SrcFit fit = StandardisedRegression(x, y, P);
    EXPECT_EQ(fit.rank, 2) << "rho " << rho;  // ill-conditioned, not rank-deficient
    for (int j = 0; j < P; ++j) {
      const double want = c[j] * Sd(x, P, j) / sy;
      EXPECT_NEAR(fit.beta[j], want, 1e-8 * std::abs(want)) << "x" << j + 1 << ", rho " << rho;
    }
  }
}

TEST(Correlation, SrcIsNanForParametersTheDesignCannotIdentify) {
  const int n = 400, P = 4;
  // x3 is x1 again (a duplicated column), then x3 = 3 x1 + 7 (collinear, not bit-identical,
  // on a large offset so that centring magnifies rounding): x1 and x3 are NaN, x2 and x4 exact.
  for (int variant = 0; variant < 2; ++variant) {
    std::vector<double> x;
    for (int i = 0; i < n; ++i) {
      const double x1 = variant ? 1e4 + 100.0 * Frac(i, 0.6180339887498949) : Frac(i, 0.6180339887498949);
      x.insert(x.end(), {x1, Frac(i, 0.4142135623730951), variant ? 3 * x1 + 7 : x1, Frac(i, 0.7320508075688772)});
    }
    const std::vector<double> c{2.0, 0.5, 1.0, -3.0};
    const std::vector<double> y = Combine(x, P, c);
    const double sy = Sd(y, 1, 0);
    const SrcFit fit = StandardisedRegression(x, y, P);
    EXPECT_EQ(fit.rank, 3) << "variant " << variant;
    EXPECT_TRUE(std::isnan(fit.beta[0])) << "variant " << variant;
    EXPECT_TRUE(std::isnan(fit.beta[2])) << "variant " << variant;
    EXPECT_FALSE(fit.constant[0] || fit.constant[2]);
    for (int j : {1, 3}) {
      const double want = c[j] * Sd(x, P, j) / sy;
      EXPECT_NEAR(fit.beta[j], want, 1e-10 * std::abs(want)) << "x" << j + 1 << ", variant " << variant;
    }
  }
  // a constant parameter: NaN (flagged constant); the others exact
  {
    std::vector<double> x;
    for (int i = 0; i < n; ++i) x.insert(x.end(), {Frac(i, 0.6180339887498949), 0.1, Frac(i, 0.4142135623730951)});
    const std::vector<double> c{1.0, 4.0, -2.0};
    const std::vector<double> y = Combine(x, 3, c);
    const double sy = Sd(y, 1, 0);
    const SrcFit fit = StandardisedRegression(x, y, 3);
    EXPECT_EQ(fit.rank, 2);
    EXPECT_TRUE(std::isnan(fit.beta[1]));
    EXPECT_TRUE(fit.constant[1]);
    EXPECT_NEAR(fit.beta[0], c[0] * Sd(x, 3, 0) / sy, 1e-12);
    EXPECT_NEAR(fit.beta[2], c[2] * Sd(x, 3, 2) / sy, 1e-12);
  }
  // a constant output: no standardised coefficient at all
  {
    std::vector<double> x;
    for (int i = 0; i < n; ++i) x.push_back(Frac(i, 0.6180339887498949));
    const SrcFit fit = StandardisedRegression(x, std::vector<double>(n, 3.0), 1);
    EXPECT_TRUE(fit.constant_output);
    EXPECT_TRUE(std::isnan(fit.beta[0]));
  }
}

TEST(Correlation, StatsWritesNanSrcAndSaysWhy) {
  // a sweep file whose x3 duplicates x1: /sensitivity/correlation/src is NaN for both, and
  // the printed correlation table carries a note naming them
  const std::string path = (fs::temp_directory_path() / "haulsim_stats_collinear.h5").string();
  const int n = 200, P = 3;
  std::vector<double> x;
  for (int i = 0; i < n; ++i) {
    const double x1 = Frac(i, 0.6180339887498949);
    x.insert(x.end(), {x1, Frac(i, 0.4142135623730951), x1});
  }
  const std::vector<double> y = Combine(x, P, {1.0, 2.0, 1.0});
  {
    io::H5File f(path, io::H5File::Mode::kCreate);
    f.WriteMatrix("/design/values", n, P, x, "1");
    f.SetAttrStrings("/design/values", "names", {"x1", "x2", "x3"});
    f.SetAttr("/design", "method", "monte_carlo");
    f.WriteVectorInt("/runs/status", std::vector<std::int64_t>(n, 1), "1");
    f.WriteVector("/results/y", y, "1");
    f.SetAttrStrings("/results", "limits", {"y <= 100"});
  }
  testing::internal::CaptureStdout();
  ASSERT_EQ(ComputeStatistics(path, "", true), 0);
  const std::string printed = testing::internal::GetCapturedStdout();
  const auto src = Read(path, "/sensitivity/correlation/src");
  ASSERT_EQ(src.size(), 3u);
  EXPECT_TRUE(std::isnan(src[0]));
  EXPECT_NEAR(src[1], 2.0 * Sd(x, P, 1) / Sd(y, 1, 0), 1e-12);
  EXPECT_TRUE(std::isnan(src[2]));
  EXPECT_NE(printed.find("note: src of y is nan for x1, x3: collinear parameters (the standardised design has rank 2 of 3)"),
            std::string::npos)
      << printed;
  fs::remove(path);
}

// --- statistics that engineers read ----------------------------------------------------

TEST(KruskalWallis, SeparatedGroupsMatchTheClosedForm) {
  // ranks 1..9 in three groups of three: mean ranks 2, 5, 8;
  // H = 12 / (9 * 10) * 3 (2^2 + 5^2 + 8^2) - 3 * 10 = 7.2; df = 2, p = exp(-H / 2)
  const std::vector<double> y = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  const std::vector<int> g = {0, 0, 0, 1, 1, 1, 2, 2, 2};
  const KruskalWallisResult kw = KruskalWallis(y, g);
  EXPECT_NEAR(kw.H, 7.2, 1e-12);
  EXPECT_EQ(kw.df, 2);
  EXPECT_EQ(kw.n, 9u);
  EXPECT_NEAR(kw.p_value, std::exp(-3.6), 1e-12);
  // H depends on ranks only: a monotone transform and a relabelling of the groups keep it
  std::vector<double> ty;
  for (double v : y) ty.push_back(std::exp(v) - 1000.0);
  EXPECT_NEAR(KruskalWallis(ty, g).H, 7.2, 1e-12);
  EXPECT_NEAR(KruskalWallis(y, {2, 2, 2, 0, 0, 0, 1, 1, 1}).H, 7.2, 1e-12);
  // eta^2: group means 2, 5, 8 about 5: SSB = 3 (9 + 0 + 9) = 54 of SST = 60
  EXPECT_NEAR(EtaSquared(y, g), 0.9, 1e-12);
}

TEST(KruskalWallis, TiesAreCorrected) {
  // A = {1, 2, 2}, B = {2, 3, 4}: ranks 1, 3, 3 | 3, 5, 6 (the three 2s share rank 3);
  // uncorrected H = 12 / 42 (7^2 / 3 + 14^2 / 3) - 21 = 7/3; one tie group of t = 3:
  // C = 1 - (27 - 3) / (216 - 6) = 186 / 210; H = (7/3) / C; df = 1, p = erfc(sqrt(H / 2))
  const KruskalWallisResult kw = KruskalWallis({1, 2, 2, 2, 3, 4}, {0, 0, 0, 1, 1, 1});
  const double H = (7.0 / 3.0) / (186.0 / 210.0);
  EXPECT_NEAR(kw.H, H, 1e-12);
  EXPECT_EQ(kw.df, 1);
  EXPECT_NEAR(kw.p_value, std::erfc(std::sqrt(H / 2)), 1e-12);
  // undefined: one group only, or every value tied
  EXPECT_TRUE(std::isnan(KruskalWallis({1, 2, 3}, {0, 0, 0}).H));
  EXPECT_TRUE(std::isnan(KruskalWallis({5, 5, 5, 5}, {0, 0, 1, 1}).H));
  // a group with no values does not count: labels 0 and 2 of three
  const KruskalWallisResult two = KruskalWallis({1, 2, 3, 4, 5, 6}, {0, 0, 0, 2, 2, 2});
  EXPECT_EQ(two.df, 1);
  // n = 6, mean ranks 2 and 5: H = 12 / 42 (6^2 / 3 * 3 ... ) = 12/42 (36 + 225) / 3 - 21
  EXPECT_NEAR(two.H, 12.0 / 42.0 * (36.0 + 225.0) / 3.0 - 21.0, 1e-12);
}

TEST(KruskalWallis, ChiSquareTailMatchesClosedForms) {
  for (double x : {1e-6, 0.3, 1.0, 2.5, 7.0, 20.0, 60.0}) {
    EXPECT_NEAR(ChiSquareSurvival(x, 2), std::exp(-x / 2), 1e-14 + 1e-12 * std::exp(-x / 2)) << x;
    EXPECT_NEAR(ChiSquareSurvival(x, 1), std::erfc(std::sqrt(x / 2)), 1e-14 + 1e-10 * std::erfc(std::sqrt(x / 2))) << x;
    EXPECT_NEAR(ChiSquareSurvival(x, 4), std::exp(-x / 2) * (1 + x / 2), 1e-14 + 1e-10 * std::exp(-x / 2) * (1 + x / 2))
        << x;
  }
  EXPECT_DOUBLE_EQ(ChiSquareSurvival(0.0, 3), 1.0);
}

TEST(EtaSquared, Invariants) {
  std::vector<double> y;
  std::vector<int> g;
  for (int i = 0; i < 60; ++i) {
    g.push_back(i % 3);
    y.push_back(3.0 * (i % 3) + std::sin(1.7 * i));  // groups differ, with spread inside
  }
  const double e = EtaSquared(y, g);
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, 1.0);
  // invariant under an affine change of units and under relabelling the groups
  std::vector<double> y2;
  for (double v : y) y2.push_back(-1e3 * v + 7e8);
  EXPECT_NEAR(EtaSquared(y2, g), e, 1e-9);
  std::vector<int> g2;
  for (int k : g) g2.push_back((k + 1) % 3);
  EXPECT_NEAR(EtaSquared(y, g2), e, 1e-14);
  // 1 when each group is constant (and they differ), 0 when the group means are equal
  std::vector<double> step, centred;
  for (int i = 0; i < 60; ++i) {
    step.push_back(g[i] * 2.0);
    centred.push_back(i % 3 == 0 ? 0.0 : (i % 6 < 3 ? 1.0 : -1.0));  // groups 1, 2: +-1 alternating, mean 0
  }
  EXPECT_NEAR(EtaSquared(step, g), 1.0, 1e-14);
  EXPECT_NEAR(EtaSquared(centred, g), 0.0, 1e-14);
  // two groups: the squared point-biserial (Pearson) correlation with the indicator
  std::vector<double> ind, yb;
  std::vector<int> gb;
  for (int i = 0; i < 40; ++i) {
    gb.push_back(i % 2);
    ind.push_back(i % 2);
    yb.push_back(i % 2 + std::cos(0.9 * i));
  }
  EXPECT_NEAR(EtaSquared(yb, gb), Pearson(ind, yb) * Pearson(ind, yb), 1e-12);
  EXPECT_TRUE(std::isnan(EtaSquared({2, 2, 2}, {0, 1, 1})));
}

TEST(Digits, EveryRowShowsItsSpread) {
  // the case: a kinetic energy of -2.76543e9 J that varies by tens of joules
  std::vector<double> v;
  for (int i = 0; i < 64; ++i) v.push_back((-2.76543e9 + 69.0 * std::fmod(i * 0.6180339887, 1.0)) / 3.6e6);  // kWh
  double m = 0;
  for (double x : v) m += x;
  m /= 64;
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  const double sd = std::sqrt(s / 63);
  const int d = DecimalsForSpread(sd, 768.2);
  const std::string q5 = FormatRowValue(Quantile(v, 0.05), d), q50 = FormatRowValue(Quantile(v, 0.5), d),
                    q95 = FormatRowValue(Quantile(v, 0.95), d);
  EXPECT_NE(q5, q50);
  EXPECT_NE(q50, q95);
  // the std printed with the row's decimals keeps three significant digits
  const double sd_printed = std::stod(FormatRowValue(sd, d));
  EXPECT_NEAR(sd_printed, sd, 0.005 * sd);
  // the old %.6g printed these identically
  char a[32], b[32];
  std::snprintf(a, sizeof a, "%.6g", Quantile(v, 0.05) * 3.6e6);
  std::snprintf(b, sizeof b, "%.6g", Quantile(v, 0.95) * 3.6e6);
  EXPECT_STREQ(a, b);
  // forces in kN with a std of about 100 kN: whole... one decimal
  EXPECT_EQ(DecimalsForSpread(101.8, 747.0), 0);
  EXPECT_EQ(DecimalsForSpread(12.1, 715.4), 1);
  EXPECT_EQ(DecimalsForSpread(0.111, 0.97), 3);
  // never more than 17 significant digits; no spread: 6 significant digits
  EXPECT_EQ(DecimalsForSpread(1e-30, 1e3), 13);
  EXPECT_EQ(DecimalsForSpread(0.0, 5.0), -1);
  EXPECT_EQ(FormatRowValue(1234.56789, -1), "1234.57");
  EXPECT_EQ(FormatRowValue(NAN, 3), "nan");
}

TEST(Quantiles, SupportRule) {
  EXPECT_FALSE(QuantileSupported(0.01, 99));
  EXPECT_TRUE(QuantileSupported(0.01, 100));
  EXPECT_FALSE(QuantileSupported(0.99, 99));
  EXPECT_TRUE(QuantileSupported(0.99, 100));
  EXPECT_FALSE(QuantileSupported(0.05, 19));
  EXPECT_TRUE(QuantileSupported(0.95, 20));
  EXPECT_FALSE(QuantileSupported(0.25, 3));
  EXPECT_TRUE(QuantileSupported(0.75, 4));
  EXPECT_FALSE(QuantileSupported(0.5, 1));
  EXPECT_TRUE(QuantileSupported(0.5, 2));
  // in a file: at n = 64, p1 and p99 are NaN and printed as "-"; at n = 128 all are there
  for (int n : {64, 128}) {
    const std::string path = ContractFile("support" + std::to_string(n), DesignMethod::kLhs, n, 1, 0.0, 1.0,
                                          [](const double* x) { return x[0]; });
    testing::internal::CaptureStdout();
    StatsOptions o;
    o.write = true;
    ASSERT_EQ(ComputeStatistics(path, o), 0);
    const std::string printed = testing::internal::GetCapturedStdout();
    const auto q = Read(path, "/statistics/y/quantiles");
    ASSERT_EQ(q.size(), 7u);
    for (int k = 1; k < 6; ++k) EXPECT_TRUE(std::isfinite(q[k])) << n << " " << k;
    EXPECT_EQ(std::isnan(q[0]), n < 100);
    EXPECT_EQ(std::isnan(q[6]), n < 100);
    EXPECT_EQ(printed.find("p1, p99 not shown") != std::string::npos, n < 100) << printed;
    fs::remove(path);
  }
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

TEST(Stats, PrintingLeavesTheFileByteIdenticalAndWriteIsExplicit) {
  const std::string path = ContractFile("readonly", DesignMethod::kLhs, 50, 2, 0.0, 1.0,
                                        [](const double* x) { return x[0] + 2 * x[1]; });
  const std::string before = FileBytes(path);
  const auto mtime = fs::last_write_time(path);
  ASSERT_FALSE(before.empty());
  // the library, print only (and CSVs elsewhere)
  testing::internal::CaptureStdout();
  StatsOptions o;
  o.csv_dir = (fs::temp_directory_path() / "haulsim_stats_readonly_csv").string();
  ASSERT_EQ(ComputeStatistics(path, o), 0);
  const std::string printed = testing::internal::GetCapturedStdout();
  EXPECT_NE(printed.find("not modified"), std::string::npos);
  EXPECT_EQ(Fnv1a(FileBytes(path)), Fnv1a(before));
  EXPECT_EQ(FileBytes(path), before);
  EXPECT_EQ(fs::last_write_time(path), mtime);
  EXPECT_TRUE(fs::exists(o.csv_dir + "/statistics.csv"));
  // the command, without --write
  const std::string cmd = std::string(HAULSIM_BINARY) + " stats " + path + " > " + path + ".out 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(Fnv1a(FileBytes(path)), Fnv1a(before));
  EXPECT_EQ(fs::last_write_time(path), mtime);
  {
    io::H5File f(path, io::H5File::Mode::kRead);
    EXPECT_FALSE(f.Exists("/statistics"));
    EXPECT_FALSE(f.Exists("/sensitivity"));
  }
  // --write stores them
  const std::string wcmd = std::string(HAULSIM_BINARY) + " stats --write " + path + " > " + path + ".out 2>&1";
  ASSERT_EQ(std::system(wcmd.c_str()), 0);
  EXPECT_NE(FileBytes(path), before);
  {
    io::H5File f(path, io::H5File::Mode::kRead);
    EXPECT_TRUE(f.Exists("/statistics/y/mean"));
    EXPECT_TRUE(f.Exists("/sensitivity/correlation/src"));
  }
  fs::remove(path);
  fs::remove(path + ".out");
  fs::remove_all(o.csv_dir);
}

TEST(Stats, AFileThatIsNotASweepExitsTwoNamingIt) {
  const std::string path = (fs::temp_directory_path() / "haulsim_stats_notasweep.h5").string();
  {
    io::H5File f(path, io::H5File::Mode::kCreate);
    f.WriteScalar("/summary/max_buff_force", 5e5, "N");
  }
  const std::string out = path + ".out";
  const std::string cmd = std::string(HAULSIM_BINARY) + " stats " + path + " > " + out + " 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  const std::string msg = FileBytes(out);
  // the file named, what it is not, and the dataset it lacks
  EXPECT_NE(msg.find(path + ": this is not a sweep file: it has no /design/values"), std::string::npos) << msg;
  fs::remove(path);
  fs::remove(out);
}

// A sweep-like file: force f (N) = 1e3 (500 + 100 slack + offset of the layout) + noise;
// energy e (J); acceleration a (m/s^2), layouts listed in `order`.
std::string LayoutFile(const std::string& name, const std::vector<std::string>& order) {
  const std::vector<std::string> layouts = {"2L+108W+2L", "2L+54W+2L+54W", "1L+36W+1L+36W+1L+36W+1L"};
  const double offset[3] = {0.0, 80.0, -60.0};
  const std::size_t n = 90;
  std::vector<double> x, f, e, a;
  std::vector<std::string> lay;
  for (std::size_t i = 0; i < n; ++i) {
    const int L = static_cast<int>(i % 3);
    // the slack is larger on some layouts, so that a raw correlation mixes the two
    const double slack = 5.0 + 15.0 * std::fmod(static_cast<double>(i) * 0.6180339887, 1.0) + 3.0 * L;
    const auto idx = std::find(order.begin(), order.end(), layouts[L]) - order.begin();
    x.insert(x.end(), {slack, static_cast<double>(idx)});
    lay.push_back(layouts[L]);
    const double noise = std::sin(2.3 * static_cast<double>(i));
    f.push_back(1e3 * (500.0 + 10.0 * slack + offset[L] + 5.0 * noise));
    e.push_back(2.6349e9 + 1e6 * noise);
    a.push_back(9.80665 * (0.5 + 0.01 * slack + 0.05 * noise));
  }
  const std::string path = (fs::temp_directory_path() / ("haulsim_stats_" + name + ".h5")).string();
  io::H5File file(path, io::H5File::Mode::kCreate);
  file.WriteMatrix("/design/values", n, 2, x, "mixed");
  file.SetAttrStrings("/design/values", "names", {"slack", "layout"});
  file.SetAttr("/design", "method", "lhs");
  file.WriteStrings("/design/layout", lay, "1");
  file.SetAttrStrings("/design/layout", "parameter", {"layout"});
  file.SetAttrStrings("/design/layout", "values", order);
  file.WriteVectorInt("/runs/status", std::vector<std::int64_t>(n, 1), "1");
  file.WriteVector("/results/max_buff_force", f, "N");
  file.WriteVector("/results/air_brake", e, "J");
  file.WriteVector("/results/max_abs_acceleration", a, "m/s^2");
  file.SetAttrStrings("/results", "limits", {"max_buff_force <= 2250 kN", "max_abs_acceleration <= 1 g"});
  return path;
}

TEST(Stats, EngineersUnitsAndTheLayoutAsACategory) {
  const std::vector<std::string> study = {"2L+108W+2L", "2L+54W+2L+54W", "1L+36W+1L+36W+1L+36W+1L"};
  const std::vector<std::string> reversed(study.rbegin(), study.rend());
  const std::string p1 = LayoutFile("cat1", study), p2 = LayoutFile("cat2", reversed);
  std::string printed[2];
  int k = 0;
  for (const std::string& p : {p1, p2}) {
    testing::internal::CaptureStdout();
    StatsOptions o;
    o.write = true;
    ASSERT_EQ(ComputeStatistics(p, o), 0);
    printed[k++] = testing::internal::GetCapturedStdout();
  }
  io::H5File a(p1, io::H5File::Mode::kRead), b(p2, io::H5File::Mode::kRead);
  // units: kN from the limit, kWh for J, g from the limit
  EXPECT_EQ(a.ReadAttrString("/statistics/max_buff_force/mean", "units"), "kN");
  EXPECT_EQ(a.ReadAttrString("/statistics/air_brake/mean", "units"), "kWh");
  EXPECT_EQ(a.ReadAttrString("/statistics/max_abs_acceleration/mean", "units"), "g");
  const std::vector<double> f = a.ReadVector("/results/max_buff_force");
  double m = 0;
  for (double v : f) m += v;
  EXPECT_NEAR(a.ReadScalar("/statistics/max_buff_force/mean"), m / static_cast<double>(f.size()) / 1e3, 1e-9);
  EXPECT_NE(printed[0].find("max_buff_force        kN"), std::string::npos) << printed[0];
  // the layout's column gets no correlation; the numeric ones do not depend on the order
  // in which the study lists the layouts, and neither do the category statistics
  const auto pa = a.ReadVector("/sensitivity/correlation/pearson"), pb = b.ReadVector("/sensitivity/correlation/pearson");
  const auto sa = a.ReadVector("/sensitivity/correlation/src"), sb = b.ReadVector("/sensitivity/correlation/src");
  const auto ra = a.ReadVector("/sensitivity/correlation/spearman");
  ASSERT_EQ(pa.size(), 6u);  // 3 outputs x 2 parameters; outputs sorted: air_brake, max_abs_acceleration, max_buff_force
  for (int o = 0; o < 3; ++o) {
    EXPECT_TRUE(std::isnan(pa[o * 2 + 1]) && std::isnan(sa[o * 2 + 1]) && std::isnan(ra[o * 2 + 1]));
    EXPECT_NEAR(pa[o * 2], pb[o * 2], 1e-12);
    EXPECT_NEAR(sa[o * 2], sb[o * 2], 1e-9);
  }
  // SRC of slack on the force, net of the layout: y = 1e4 slack + layout offset + noise, so
  // 1e4 sd(slack) / sd(y); the raw Pearson correlation mixes in the layout (slack is
  // larger on the layouts with offsets +80 kN and -60 kN)
  {
    const std::vector<double> x = a.ReadVector("/design/values");
    std::vector<double> slack;
    for (std::size_t r = 0; r < f.size(); ++r) slack.push_back(x[2 * r]);
    const double expected = 1e4 * Sd(slack, 1, 0) / Sd(f, 1, 0);
    EXPECT_NEAR(sa[2 * 2], expected, 0.01);
    EXPECT_GT(std::abs(pa[2 * 2] - expected), 0.05);
  }
  const auto ha = a.ReadVector("/sensitivity/categorical/kruskal_wallis_H"),
             hb = b.ReadVector("/sensitivity/categorical/kruskal_wallis_H");
  const auto ea = a.ReadVector("/sensitivity/categorical/eta_squared"), eb = b.ReadVector("/sensitivity/categorical/eta_squared");
  for (int o = 0; o < 3; ++o) {
    EXPECT_NEAR(ha[o], hb[o], 1e-9);
    EXPECT_NEAR(ea[o], eb[o], 1e-12);
  }
  EXPECT_LT(a.ReadVector("/sensitivity/categorical/p_value")[2], 1e-6);  // the force differs by layout
  // per-layout rows in the study's order
  EXPECT_EQ(a.ReadAttrStrings("/statistics/max_buff_force/by_layout/mean", "layouts"), study);
  EXPECT_EQ(b.ReadAttrStrings("/statistics/max_buff_force/by_layout/mean", "layouts"), reversed);
  const auto ma = a.ReadVector("/statistics/max_buff_force/by_layout/mean"),
             mb = b.ReadVector("/statistics/max_buff_force/by_layout/mean");
  for (int l = 0; l < 3; ++l) EXPECT_NEAR(ma[l], mb[2 - l], 1e-9);
  const auto first = printed[1].find("1L+36W+1L+36W+1L+36W+1L"), second = printed[1].find("2L+108W+2L  ");
  EXPECT_LT(first, second) << printed[1];
  const std::string corr = printed[0].substr(printed[0].find("\ncorrelation\n"));
  EXPECT_EQ(corr.find("layout   "), std::string::npos) << corr;  // no correlation row for the layout
  EXPECT_NE(corr.find("max_buff_force        slack"), std::string::npos) << corr;
  fs::remove(p1);
  fs::remove(p2);
}

}  // namespace
}  // namespace haulsim::sweep
