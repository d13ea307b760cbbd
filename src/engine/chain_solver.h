// The linear system of each rosenbrock2 step (integrator.cc): because the train is a
// chain, W' = M - g h C - g^2 h^2 K is tridiagonal, symmetric and diagonally
// dominant. Row i reads
//   -e_{i-1} x_{i-1} + (M_i + e_{i-1} + e_i) x_i - e_i x_{i+1} = r_i,
//   e_j = g h C_j + (g h)^2 K_j  (connection j joins vehicles j and j + 1),
// with e_{-1} = e_{n-1} = 0. Rows of vehicles held by their starting resistance are
// pinned to x_i = 0.
//
// Elimination is a chain of dependent divisions (factor) and multiply-adds (solves),
// each row waiting for the one before, so its time is the length of the longest
// chain, not the count of operations. Trains of 8 vehicles or more are cut into two
// halves at connection h - 1 (h = n / 2), and each half is eliminated from both of
// its ends at once: four independent chains of about n / 4 rows. The cut's coupling
// is moved to the right-hand side: with x_h known, half A is
//   x_A = y_A + g_A x_h,   g_A = A_A^-1 (e_{h-1} u_{h-1}),
// and half B likewise in x_{h-1} (the spikes g, computed once per factorisation).
// The two rows at the cut then give x_{h-1} and x_h in closed form, and one
// element-wise pass adds the spikes. Smaller trains are one half with no cut (two
// chains: the rows from the top and from the bottom meet in the middle).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace haulsim::chain {

struct Factors {
  // per row: 1/pivot, the multiplier of the rows already eliminated, and the
  // back-substitution coefficient (FactorHalf in chain_solver.cc)
  std::vector<double> inv_pivot, multiplier, back;
  std::vector<double> spike;  // g_A on half A's rows, g_B on half B's (two halves only)
  double inv_cut = 0.0;       // 1 / (1 - g_A[h-1] g_B[h])
  void Resize(std::size_t n);
};

// Factors W' for the couplings e_j = gh C_j + gh^2 K_j and the masses M (n rows).
void Factor(std::size_t n, const double* M, const double* C, const double* K, const std::uint8_t* stuck, double gh,
            Factors& f);

// Solves W' x = r with f; r is overwritten (it holds the eliminated right-hand side
// on return), and x may be r.
void Solve(std::size_t n, const Factors& f, double* r, double* x);

}  // namespace haulsim::chain
