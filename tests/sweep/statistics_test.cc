// Statistics and sensitivity indices against known answers (src/sweep/statistics.cc).
#include "sweep/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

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

}  // namespace
}  // namespace haulsim::sweep
