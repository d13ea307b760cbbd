#include <cstdint>
#include <stdexcept>
#include "sweep/design.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "sweep/rng.h"

namespace haulsim::sweep {
namespace {

// Joe & Kuo (2008) direction numbers, file new-joe-kuo-6.21201, dimensions 2 to 32:
// degree s, coefficient a, initial numbers m_1..m_s.
struct JoeKuo {
  int s, a;
  int m[7];
};
constexpr JoeKuo kJoeKuo[] = {
    {1, 0, {1}},                       {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},                 {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},              {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},          {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},         {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},         {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},       {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},    {6, 19, {1, 1, 1, 15, 7, 5}},
    {6, 22, {1, 3, 1, 15, 13, 25}},    {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}}, {7, 4, {1, 3, 7, 13, 13, 15, 69}},
    {7, 7, {1, 1, 3, 13, 7, 35, 63}},  {7, 8, {1, 3, 5, 9, 1, 25, 53}},
    {7, 14, {1, 3, 1, 13, 9, 35, 107}}, {7, 19, {1, 3, 1, 5, 27, 61, 31}},
    {7, 21, {1, 1, 5, 11, 19, 41, 61}}, {7, 28, {1, 3, 5, 3, 3, 13, 69}},
    {7, 31, {1, 1, 7, 13, 1, 19, 1}},  {7, 32, {1, 3, 7, 5, 13, 19, 59}},
    {7, 37, {1, 1, 3, 9, 25, 29, 41}}, {7, 41, {1, 3, 5, 13, 23, 1, 55}},
    {7, 42, {1, 3, 7, 3, 13, 59, 17}},
};
constexpr int kBits = 52;

// Direction numbers v_1..v_kBits of a dimension, scaled to 2^kBits.
std::vector<std::uint64_t> Directions(int dim) {
  std::vector<std::uint64_t> v(kBits + 1, 0);
  if (dim == 0) {
    for (int i = 1; i <= kBits; ++i) v[i] = 1ULL << (kBits - i);
    return v;
  }
  const JoeKuo& jk = kJoeKuo[dim - 1];
  const int s = jk.s;
  for (int i = 1; i <= std::min(s, kBits); ++i) v[i] = static_cast<std::uint64_t>(jk.m[i - 1]) << (kBits - i);
  for (int i = s + 1; i <= kBits; ++i) {
    v[i] = v[i - s] ^ (v[i - s] >> s);
    for (int k = 1; k < s; ++k)
      if ((jk.a >> (s - 1 - k)) & 1) v[i] ^= v[i - k];
  }
  return v;
}

std::uint64_t SobolBits(std::uint64_t index, const std::vector<std::uint64_t>& v) {
  // Gray-code free form: x = XOR of v_k over the set bits of index's Gray code
  const std::uint64_t g = index ^ (index >> 1);
  std::uint64_t x = 0;
  for (int k = 1; k <= kBits && (g >> (k - 1)) != 0; ++k)
    if ((g >> (k - 1)) & 1) x ^= v[k];
  return x;
}

bool PowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

// Scrambled Sobol rows: a random digital shift per dimension (XOR of seeded bits),
// skipping the origin; dims offset lets Saltelli take A and B from one sequence.
void SobolRows(int rows, int dims, std::uint64_t seed, std::vector<double>& out) {
  if (dims > kSobolMaxDimensions)
    throw std::invalid_argument("the Sobol design supports at most " + std::to_string(kSobolMaxDimensions) +
                                " dimensions, the study needs " + std::to_string(dims));
  out.assign(static_cast<std::size_t>(rows) * dims, 0.0);
  for (int d = 0; d < dims; ++d) {
    const std::vector<std::uint64_t> v = Directions(d);
    const std::uint64_t shift = HashWords(seed, 0, 0x50B0 + d, 0) >> (64 - kBits);
    for (int r = 0; r < rows; ++r) {
      const std::uint64_t x = SobolBits(static_cast<std::uint64_t>(r) + 1, v) ^ shift;
      out[static_cast<std::size_t>(r) * dims + d] = (static_cast<double>(x) + 0.5) * 0x1.0p-52;
    }
  }
}

}  // namespace

const char* DesignMethodName(DesignMethod m) {
  switch (m) {
    case DesignMethod::kGrid: return "grid";
    case DesignMethod::kMonteCarlo: return "monte_carlo";
    case DesignMethod::kLhs: return "lhs";
    case DesignMethod::kSobol: return "sobol";
    case DesignMethod::kSaltelli: return "saltelli";
    case DesignMethod::kMorris: return "morris";
  }
  return "?";
}

double SobolPoint(std::uint64_t index, int dim) {
  if (dim < 0 || dim >= kSobolMaxDimensions) throw std::out_of_range("Sobol dimension out of range");
  return static_cast<double>(SobolBits(index, Directions(dim))) * 0x1.0p-52;
}

std::size_t DesignRows(const DesignSpec& s, int P) {
  std::size_t n = 1;
  const auto times = [&n](std::size_t k) {
    if (k != 0 && n > SIZE_MAX / k) throw std::length_error("the run count overflows");
    n *= k;
  };
  switch (s.method) {
    case DesignMethod::kGrid:
      for (int l : s.grid_levels) times(static_cast<std::size_t>(std::max(l, 0)));
      return n;
    case DesignMethod::kSaltelli:
      times(static_cast<std::size_t>(std::max(s.samples, 0)));
      times(static_cast<std::size_t>(P + 2));
      return n;
    case DesignMethod::kMorris:
      times(static_cast<std::size_t>(std::max(s.samples, 0)));
      times(static_cast<std::size_t>(P + 1));
      return n;
    default: return static_cast<std::size_t>(std::max(s.samples, 0));
  }
}

std::string DesignRowsText(const DesignSpec& s, int P) {
  std::string text;
  const auto factor = [&text](std::size_t k) { text += (text.empty() ? "" : " x ") + std::to_string(k); };
  switch (s.method) {
    case DesignMethod::kGrid:
      for (int l : s.grid_levels) factor(static_cast<std::size_t>(std::max(l, 0)));
      return text + " (grid levels per parameter)";
    case DesignMethod::kSaltelli:
      factor(static_cast<std::size_t>(s.samples));
      factor(static_cast<std::size_t>(P + 2));
      return text + " (samples x (P + 2))";
    case DesignMethod::kMorris:
      factor(static_cast<std::size_t>(s.samples));
      factor(static_cast<std::size_t>(P + 1));
      return text + " (samples x (P + 1))";
    default: return std::to_string(s.samples) + " (samples)";
  }
}

Design BuildDesign(const DesignSpec& s, int P) {
  Design d;
  d.method = s.method;
  d.P = P;
  const int N = s.samples;
  if (P < 1) throw std::invalid_argument("a study needs at least one [[parameter]]");
  if (s.method != DesignMethod::kGrid && N < 1) throw std::invalid_argument("samples must be >= 1");
  switch (s.method) {
    case DesignMethod::kGrid: {
      if (static_cast<int>(s.grid_levels.size()) != P) throw std::invalid_argument("grid: one level count per parameter");
      const std::size_t rows = DesignRows(s, P);
      d.u.assign(rows * P, 0.0);
      d.grid_index.assign(rows, std::vector<int>(P, 0));
      for (std::size_t r = 0; r < rows; ++r) {
        std::size_t rem = r;
        for (int p = P - 1; p >= 0; --p) {  // the last parameter varies fastest
          const int L = s.grid_levels[p];
          const int k = static_cast<int>(rem % L);
          rem /= L;
          d.grid_index[r][p] = k;
          d.u[r * P + p] = L == 1 ? 0.5 : static_cast<double>(k) / (L - 1);
        }
      }
      break;
    }
    case DesignMethod::kMonteCarlo: {
      d.u.resize(static_cast<std::size_t>(N) * P);
      for (int r = 0; r < N; ++r) {
        CounterRng rng(s.seed, static_cast<std::uint64_t>(r), 0xD5);
        for (int p = 0; p < P; ++p) d.u[static_cast<std::size_t>(r) * P + p] = rng.Uniform();
      }
      break;
    }
    case DesignMethod::kLhs: {
      // one point per stratum in every dimension: a seeded permutation per dimension
      d.u.resize(static_cast<std::size_t>(N) * P);
      for (int p = 0; p < P; ++p) {
        std::vector<int> perm(N);
        std::iota(perm.begin(), perm.end(), 0);
        CounterRng shuffle(s.seed, 0, 0x1A5 + p);
        for (int i = N - 1; i > 0; --i) std::swap(perm[i], perm[shuffle.Below(static_cast<std::uint64_t>(i) + 1)]);
        for (int r = 0; r < N; ++r) {
          CounterRng jitter(s.seed, static_cast<std::uint64_t>(r), 0x1A50 + p);
          d.u[static_cast<std::size_t>(r) * P + p] = (perm[r] + jitter.Uniform()) / N;
        }
      }
      break;
    }
    case DesignMethod::kSobol: SobolRows(N, P, s.seed, d.u); break;
    case DesignMethod::kSaltelli: {
      if (!PowerOfTwo(N))
        throw std::invalid_argument("the saltelli design needs a power of two base samples (got " + std::to_string(N) +
                                    "; use " + std::to_string(1 << static_cast<int>(std::log2(std::max(N, 1)))) +
                                    " or " + std::to_string(2 << static_cast<int>(std::log2(std::max(N, 1)))) + ")");
      std::vector<double> ab;
      SobolRows(N, 2 * P, s.seed, ab);  // A = first P columns, B = last P
      d.u.reserve(static_cast<std::size_t>(N) * (P + 2) * P);
      for (int j = 0; j < N; ++j) {
        const double* A = &ab[static_cast<std::size_t>(j) * 2 * P];
        const double* B = A + P;
        d.u.insert(d.u.end(), A, A + P);
        for (int i = 0; i < P; ++i) {
          for (int p = 0; p < P; ++p) d.u.push_back(p == i ? B[p] : A[p]);
        }
        d.u.insert(d.u.end(), B, B + P);
      }
      break;
    }
    case DesignMethod::kMorris: {
      const int levels = s.morris_levels;
      if (levels < 2 || levels % 2) throw std::invalid_argument("morris levels must be an even number >= 2");
      const double delta = levels / (2.0 * (levels - 1));
      for (int t = 0; t < N; ++t) {
        CounterRng rng(s.seed, static_cast<std::uint64_t>(t), 0x3022);
        std::vector<double> x(P);
        // base point on the grid {0, 1/(p-1), ..., 1 - delta}
        const int base_levels = levels / 2;
        for (int p = 0; p < P; ++p) x[p] = static_cast<double>(rng.Below(base_levels)) / (levels - 1);
        std::vector<int> order(P);
        std::iota(order.begin(), order.end(), 0);
        for (int i = P - 1; i > 0; --i) std::swap(order[i], order[rng.Below(static_cast<std::uint64_t>(i) + 1)]);
        // start with some coordinates shifted up by delta (random signs)
        std::vector<bool> up(P);
        for (int p = 0; p < P; ++p) up[p] = rng.Uniform() < 0.5;
        std::vector<double> cur(P);
        for (int p = 0; p < P; ++p) cur[p] = up[p] ? x[p] : x[p] + delta;
        d.u.insert(d.u.end(), cur.begin(), cur.end());
        for (int k = 0; k < P; ++k) {
          const int p = order[k];
          cur[p] += up[p] ? delta : -delta;  // one coordinate moves by +-delta per step
          d.u.insert(d.u.end(), cur.begin(), cur.end());
        }
      }
      break;
    }
  }
  return d;
}

}  // namespace haulsim::sweep
