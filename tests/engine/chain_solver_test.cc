// The tridiagonal system of the rosenbrock2 step (engine/chain_solver.h) against
// Gaussian elimination of the dense matrix in long double, for trains of 1 to 40
// vehicles (both the whole-chain and the two-halves elimination), with pinned rows
// and with couplings from far below to far above the masses.
#include "engine/chain_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace haulsim {
namespace {

struct Case {
  std::vector<double> M, C, K, r;
  std::vector<std::uint8_t> stuck;
  double gh;
};

Case MakeCase(std::size_t n, double gh, double stiffness, double stuck_share, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Case c;
  c.gh = gh;
  for (std::size_t i = 0; i < n; ++i) {
    c.M.push_back(2.0e4 + 1.3e5 * u(gen));
    c.C.push_back(u(gen) < 0.3 ? 0.0 : 1.0e8 * u(gen));  // friction band: up to 1e8 N s/m
    c.K.push_back(u(gen) < 0.3 ? 0.0 : stiffness * u(gen));
    c.r.push_back(2.0 * u(gen) - 1.0);
    c.stuck.push_back(u(gen) < stuck_share ? 1 : 0);
  }
  return c;
}

// x of the dense system, pinned rows replaced by x_i = 0 and their columns dropped.
std::vector<long double> DenseSolve(const Case& c) {
  const std::size_t n = c.M.size();
  std::vector<std::vector<long double>> A(n, std::vector<long double>(n + 1, 0.0L));
  auto e = [&](std::size_t j) { return (long double)c.gh * c.C[j] + (long double)c.gh * c.gh * c.K[j]; };
  for (std::size_t i = 0; i < n; ++i) {
    if (c.stuck[i]) {
      A[i][i] = 1.0L;
      continue;
    }
    A[i][i] = c.M[i];
    if (i > 0) {
      A[i][i] += e(i - 1);
      if (!c.stuck[i - 1]) A[i][i - 1] = -e(i - 1);
    }
    if (i + 1 < n) {
      A[i][i] += e(i);
      if (!c.stuck[i + 1]) A[i][i + 1] = -e(i);
    }
    A[i][n] = c.r[i];
  }
  for (std::size_t k = 0; k < n; ++k) {  // diagonally dominant: no pivoting needed
    for (std::size_t i = k + 1; i < n; ++i) {
      const long double f = A[i][k] / A[k][k];
      if (f == 0.0L) continue;
      for (std::size_t j = k; j <= n; ++j) A[i][j] -= f * A[k][j];
    }
  }
  std::vector<long double> x(n);
  for (std::size_t k = n; k-- > 0;) {
    long double s = A[k][n];
    for (std::size_t j = k + 1; j < n; ++j) s -= A[k][j] * x[j];
    x[k] = s / A[k][k];
  }
  return x;
}

// The largest error of chain::Solve over the largest |x|.
double RelativeError(const Case& c) {
  const std::size_t n = c.M.size();
  chain::Factors f;
  f.Resize(n);
  chain::Factor(n, c.M.data(), c.C.data(), c.K.data(), c.stuck.data(), c.gh, f);
  std::vector<double> r = c.r, x(n, 0.0);
  chain::Solve(n, f, r.data(), x.data());
  const std::vector<long double> ref = DenseSolve(c);
  long double err = 0.0L, scale = 0.0L;
  for (std::size_t i = 0; i < n; ++i) {
    if (c.stuck[i]) {
      EXPECT_EQ(x[i], 0.0) << "pinned row " << i << " of " << n;
    }
    err = std::max(err, std::fabs(x[i] - ref[i]));
    scale = std::max(scale, std::fabs(ref[i]));
  }
  return static_cast<double>(err / std::max(scale, 1e-300L));
}

TEST(ChainSolver, MatchesDenseEliminationForEveryTrainLength) {
  unsigned seed = 1;
  for (std::size_t n = 1; n <= 40; ++n) {
    for (double gh : {1.7e-4, 3.4e-3, 0.85}) {  // steps of 0.1 ms to 0.5 s (g = 1.707)
      for (double stuck_share : {0.0, 0.2}) {
        const Case c = MakeCase(n, gh, 2.6e8, stuck_share, seed++);
        EXPECT_LT(RelativeError(c), 1e-11) << "n = " << n << ", gh = " << gh << ", stuck " << stuck_share;
      }
    }
  }
}

// Long steps on solid gears: couplings 10^6 times the masses, where the cut's two rows
// are nearly dependent (g_A g_B close to 1).
TEST(ChainSolver, HoldsWithCouplingsFarAboveTheMasses) {
  for (std::size_t n : {8u, 9u, 56u, 112u, 113u}) {
    const Case c = MakeCase(n, 0.85, 1.0e11, 0.0, 100 + static_cast<unsigned>(n));
    EXPECT_LT(RelativeError(c), 1e-9) << "n = " << n;
  }
}

// A train cut at its middle connection with only that connection pinned on either side.
TEST(ChainSolver, PinnedRowsAtTheCut) {
  for (std::size_t n : {8u, 11u, 112u}) {
    for (int which = 0; which < 3; ++which) {
      Case c = MakeCase(n, 3.4e-3, 2.6e8, 0.0, 7 + which);
      const std::size_t h = n / 2;
      if (which != 1) c.stuck[h - 1] = 1;
      if (which != 0) c.stuck[h] = 1;
      EXPECT_LT(RelativeError(c), 1e-11) << "n = " << n << ", case " << which;
    }
  }
}

}  // namespace
}  // namespace haulsim
