// The tridiagonal system of each rosenbrock2 step (chain_solver.h).
#include "engine/chain_solver.h"

#include <algorithm>

namespace haulsim::chain {
namespace {

// Trains of this many vehicles or more are cut into two halves (chain_solver.h). Each
// half must have at least three rows, so that both of its chains have a row.
constexpr std::size_t kMinVehiclesToCut = 8;

// Rows [lo, hi): the top chain eliminates rows lo .. mid - 1 downwards, the bottom
// chain rows hi - 1 .. mid + 1 upwards, and they meet in row mid.
struct Half {
  std::size_t lo, hi, mid, n_top, n_bottom;
};

Half MakeHalf(std::size_t lo, std::size_t hi) {
  const std::size_t rows = hi - lo;
  return {lo, hi, lo + rows / 2, rows / 2, rows - 1 - rows / 2};  // n_top is n_bottom or n_bottom + 1
}

// The rows that every chain of the halves H[0..NH) has (the loops that run them all
// interleaved); the rest of each half's rows follow on their own.
template <int NH>
std::size_t CommonRows(const Half* H) {
  std::size_t common = H[0].n_bottom;
  for (int s = 1; s < NH; ++s) common = std::min(common, H[s].n_bottom);
  return common;
}

// Eliminates the halves H[0..NH) of W', their chains interleaved. Rows from the top
// eliminate their coupling upwards (Thomas): inv_pivot, multiplier = a_i / pivot and
// back = c_i / pivot. Rows from the bottom eliminate their coupling downwards:
// multiplier = c_i / pivot and back = a_i / pivot. The middle row keeps 1 / pivot,
// a_mid and c_mid. A cut coupling stays in the diagonal of both its rows and leaves
// their elimination (it is the spikes' right-hand side). Pinned rows get 0 in all
// three. With two halves, the spikes' right-hand sides are eliminated on the way:
// the rows at the cut start their chains (half A's from the bottom, half B's from the
// top) with e_{h-1} / pivot = -multiplier, each next row multiplies by -multiplier,
// and every other row of the spikes is 0.
template <int NH>
void FactorHalves(std::size_t n, const double* M, const double* C, const double* K, const std::uint8_t* stuck,
                  double gh, const Half* H, Factors& f) {
  double* g = f.spike.data();
  double g_cut[2] = {1.0, 1.0};  // the spikes' chains: half A's bottom, half B's top
  double* ib = f.inv_pivot.data();
  double* fa = f.multiplier.data();
  double* bc = f.back.data();
  auto e = [&](std::size_t j) { return gh * C[j] + gh * gh * K[j]; };  // connection j, j + 1
  // One row of either chain. e_left = e_{i-1} and e_right = e_i couple it to its
  // neighbours; the near one leads to the rows already eliminated. carry is the
  // previous row's back-substitution coefficient on entry and this row's on return.
  auto eliminate = [&](std::size_t i, double e_left, double e_right, bool from_top, double& carry) {
    if (stuck[i]) {
      ib[i] = fa[i] = bc[i] = carry = 0.0;
      return;
    }
    const double e_near = from_top ? e_left : e_right, e_far = from_top ? e_right : e_left;
    const double inv = 1.0 / (M[i] + e_left + e_right + e_near * carry);
    ib[i] = inv;
    fa[i] = -e_near * inv;
    bc[i] = carry = -e_far * inv;
  };
  double carry_top[NH], carry_bottom[NH], e_up[NH], e_down[NH];
  for (int s = 0; s < NH; ++s) {
    carry_top[s] = carry_bottom[s] = 0.0;
    e_up[s] = H[s].lo > 0 ? e(H[s].lo - 1) : 0.0;  // a cut coupling, or none at the ends
    e_down[s] = H[s].hi < n ? e(H[s].hi - 1) : 0.0;
  }
  auto top = [&](int s, std::size_t k) {
    const std::size_t i = H[s].lo + k;
    const double e_i = e(i);
    eliminate(i, e_up[s], e_i, true, carry_top[s]);
    e_up[s] = e_i;
    if (NH == 2) g[i] = s == 1 ? (g_cut[1] = -fa[i] * g_cut[1]) : 0.0;
  };
  auto bottom = [&](int s, std::size_t k) {
    const std::size_t j = H[s].hi - 1 - k;
    const double e_jm1 = e(j - 1);
    eliminate(j, e_jm1, e_down[s], false, carry_bottom[s]);
    e_down[s] = e_jm1;
    if (NH == 2) g[j] = s == 0 ? (g_cut[0] = -fa[j] * g_cut[0]) : 0.0;
  };
  const std::size_t common = CommonRows<NH>(H);
  for (std::size_t k = 0; k < common; ++k) {
    for (int s = 0; s < NH; ++s) {
      top(s, k);
      bottom(s, k);
    }
  }
  for (int s = 0; s < NH; ++s) {
    const Half& h = H[s];
    for (std::size_t k = common; k < h.n_bottom; ++k) {
      top(s, k);
      bottom(s, k);
    }
    if (h.n_top > h.n_bottom) top(s, h.n_bottom);
    // the middle row: e_up = e_{mid-1}, e_down = e_mid (none at the ends of the train)
    const double a_m = h.n_top > 0 ? -e_up[s] : 0.0, c_m = h.n_bottom > 0 ? -e_down[s] : 0.0;
    ib[h.mid] = stuck[h.mid] ? 0.0
                             : 1.0 / (M[h.mid] - a_m - c_m - a_m * carry_top[s] - c_m * carry_bottom[s]);
    fa[h.mid] = a_m;
    bc[h.mid] = c_m;
    // half A's spike reaches its middle row from the bottom, half B's from the top
    if (NH == 2) g[h.mid] = -(s == 0 ? c_m * g_cut[0] : a_m * g_cut[1]) * ib[h.mid];
  }
}

// Back-substitutes the halves H[0..NH) from their middle rows (x_mid in x, r
// eliminated): x may be r.
template <int NH>
void BackHalves(const Half* H, const Factors& f, const double* r, double* x) {
  const double* bc = f.back.data();
  double up[NH], down[NH];  // the rows before, towards the top and the bottom
  auto backward = [&](int s, std::size_t k) {
    const std::size_t i = H[s].lo + k, j = H[s].hi - 1 - k;
    up[s] = x[i] = r[i] - bc[i] * up[s];
    down[s] = x[j] = r[j] - bc[j] * down[s];
  };
  const std::size_t common = CommonRows<NH>(H);
  for (int s = 0; s < NH; ++s) {
    const Half& h = H[s];
    up[s] = down[s] = x[h.mid];
    const std::size_t extra = h.lo + h.n_bottom;  // the top chain's last row, when it has one more
    if (h.n_top > h.n_bottom) up[s] = x[extra] = r[extra] - bc[extra] * up[s];
    for (std::size_t k = h.n_bottom; k-- > common;) backward(s, k);
  }
  for (std::size_t k = common; k-- > 0;)
    for (int s = 0; s < NH; ++s) backward(s, k);
}

// Solves the halves H[0..NH) with the factors of FactorHalves, their chains
// interleaved: r is eliminated in place, then x back-substituted (x may be r).
template <int NH>
void SolveHalves(const Half* H, const Factors& f, double* r, double* x) {
  const double* ib = f.inv_pivot.data();
  const double* fa = f.multiplier.data();
  const double* bc = f.back.data();
  double y[NH], z[NH];  // the rows before, from the top and the bottom
  for (int s = 0; s < NH; ++s) y[s] = z[s] = 0.0;
  auto forward = [&](int s, std::size_t k) {
    const std::size_t i = H[s].lo + k, j = H[s].hi - 1 - k;
    y[s] = r[i] = r[i] * ib[i] - fa[i] * y[s];
    z[s] = r[j] = r[j] * ib[j] - fa[j] * z[s];
  };
  const std::size_t common = CommonRows<NH>(H);
  for (std::size_t k = 0; k < common; ++k)
    for (int s = 0; s < NH; ++s) forward(s, k);
  for (int s = 0; s < NH; ++s) {
    const Half& h = H[s];
    for (std::size_t k = common; k < h.n_bottom; ++k) forward(s, k);
    const std::size_t extra = h.lo + h.n_bottom;
    if (h.n_top > h.n_bottom) y[s] = r[extra] = r[extra] * ib[extra] - fa[extra] * y[s];
    x[h.mid] = (r[h.mid] - fa[h.mid] * y[s] - bc[h.mid] * z[s]) * ib[h.mid];
  }
  BackHalves<NH>(H, f, r, x);
}

}  // namespace

void Factors::Resize(std::size_t n) {
  for (auto* a : {&inv_pivot, &multiplier, &back, &spike}) a->assign(n, 0.0);
  inv_cut = 0.0;
}

void Factor(std::size_t n, const double* M, const double* C, const double* K, const std::uint8_t* stuck, double gh,
            Factors& f) {
  if (n < kMinVehiclesToCut) {
    const Half whole = MakeHalf(0, n);
    FactorHalves<1>(n, M, C, K, stuck, gh, &whole, f);
    return;
  }
  const std::size_t h = n / 2;
  const Half halves[2] = {MakeHalf(0, h), MakeHalf(h, n)};
  // with the spikes A_A g_A = e_{h-1} u_{h-1} and A_B g_B = e_{h-1} u_h eliminated
  // up to their middle rows; their back-substitution is left
  FactorHalves<2>(n, M, C, K, stuck, gh, halves, f);
  double* g = f.spike.data();
  BackHalves<2>(halves, f, g, g);
  f.inv_cut = 1.0 / (1.0 - g[h - 1] * g[h]);
}

void Solve(std::size_t n, const Factors& f, double* r, double* x) {
  if (n < kMinVehiclesToCut) {
    const Half whole = MakeHalf(0, n);
    SolveHalves<1>(&whole, f, r, x);
    return;
  }
  const std::size_t h = n / 2;
  const Half halves[2] = {MakeHalf(0, h), MakeHalf(h, n)};
  SolveHalves<2>(halves, f, r, x);
  // x holds y_A and y_B. The rows at the cut: x_{h-1} = y_{h-1} + g_{h-1} x_h and
  // x_h = y_h + g_h x_{h-1}.
  const double* g = f.spike.data();
  const double x_a = (x[h - 1] + g[h - 1] * x[h]) * f.inv_cut;
  const double x_b = x[h] + g[h] * x_a;
  for (std::size_t i = 0; i < h; ++i) x[i] += g[i] * x_b;
  for (std::size_t i = h; i < n; ++i) x[i] += g[i] * x_a;
}

}  // namespace haulsim::chain
