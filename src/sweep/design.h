// Experimental designs: the unit-cube points of a study (docs/study.md).
// Every design is a pure function of (method, sizes, seed): shards, resumes and
// replays all agree on it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace haulsim::sweep {

enum class DesignMethod { kGrid, kMonteCarlo, kLhs, kSobol, kSaltelli, kMorris };
const char* DesignMethodName(DesignMethod m);

// Sobol points with the direction numbers of Joe and Kuo (new-joe-kuo-6.21201, the
// first 32 dimensions): point `index` (0-based, index 0 is the origin), coordinate
// `dim` (0-based). Unscrambled. Throws std::out_of_range beyond 32 dimensions.
double SobolPoint(std::uint64_t index, int dim);
inline constexpr int kSobolMaxDimensions = 32;

struct DesignSpec {
  DesignMethod method = DesignMethod::kMonteCarlo;
  int samples = 16;            // runs (MC, LHS, Sobol); base samples N (Saltelli); trajectories (Morris)
  int morris_levels = 4;       // p
  std::vector<int> grid_levels;  // per parameter (grid)
  std::uint64_t seed = 1;
};

// Rows x P points in [0, 1) (for grid: row-major level indices k / (levels - 1) are
// not used; see GridLevels). Saltelli rows: for each base row j, A_j, AB_j^(1..P),
// B_j (the SALib order), N (P + 2) rows. Morris: trajectories of P + 1 rows.
struct Design {
  DesignMethod method;
  int P = 0;
  std::vector<double> u;          // rows x P, row-major
  std::vector<std::vector<int>> grid_index;  // grid only: level index per row and parameter
  std::size_t rows() const { return P > 0 ? u.size() / static_cast<std::size_t>(P) : 0; }
  double at(std::size_t row, int p) const { return u[row * static_cast<std::size_t>(P) + static_cast<std::size_t>(p)]; }
};

// Throws std::invalid_argument naming what is wrong (e.g. a Saltelli base count that
// is not a power of two).
Design BuildDesign(const DesignSpec& spec, int P);
// Number of rows the spec yields.
// Throws std::length_error if the count does not fit a size_t.
std::size_t DesignRows(const DesignSpec& spec, int P);
// The product that gives the run count, as text ("1000 x 1000 x ... (grid levels per parameter)").
std::string DesignRowsText(const DesignSpec& spec, int P);
// The most runs a design may have (the largest samples a study may ask for).
constexpr std::size_t kMaxDesignRuns = 10000000;

}  // namespace haulsim::sweep
