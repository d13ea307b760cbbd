// The four-lane exp of the kernels (engine/exp.h, kernel::ExpAvx2Fma): its table
// against 2^(k/128) itself, and every lane against glibc's exp to the bit.
#include "engine/exp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "engine/connection_kernel.h"

namespace haulsim {
namespace {

double FromBits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Entry 2k + 1 (plus k * 2^45) is 2^(k/128) rounded to the nearest double, and entry
// 2k the tail that makes H (1 + T) equal 2^(k/128) to far below an ulp of H. Checked
// in long double (64 bits), independently of how exp.cc computes them.
TEST(GlibcExpTable, HoldsTwoToTheKOver128AndItsTail) {
  const std::uint64_t* t = GlibcExpTable();
  for (std::uint64_t k = 0; k < 128; ++k) {
    const double H = FromBits(t[2 * k + 1] + (k << 45));
    const double T = FromBits(t[2 * k]);
    const long double exact = std::exp2l(static_cast<long double>(k) / 128.0L);
    const long double ulp = std::ldexp(1.0L, -52);  // of H in [1, 2)
    EXPECT_LE(std::fabs(static_cast<long double>(H) - exact), 0.5L * ulp + 1e-18L) << "k = " << k;
    EXPECT_LE(std::fabs(T), 0x1.0p-53) << "k = " << k;
    // H T carries what H misses: the rest is the long double's own error
    EXPECT_LE(std::fabs(static_cast<long double>(H) + static_cast<long double>(H) * T - exact), 4e-19L)
        << "k = " << k;
  }
}

#if defined(__x86_64__)
bool HasAvx2Fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

// On a processor with AVX2 and FMA the self-check must pass: if it failed there, the
// kernels would quietly fall back to exp one by one.
TEST(VectorExp, UsedWhereTheProcessorHasAvx2AndFma) { EXPECT_EQ(ExpVectorised(), HasAvx2Fma()); }

TEST(VectorExp, EveryLaneIsGlibcsExpToTheBit) {
  if (!HasAvx2Fma()) GTEST_SKIP() << "no AVX2 and FMA on this processor";
  // 4 million arguments: both signs over several spans (the Stribeck term's are in
  // [-50, 0]), and the edges of glibc's fast path
  constexpr std::size_t kCount = 1 << 22;
  std::vector<double> x(kCount), y(kCount);
  std::uint64_t s = 88172645463325252ull;
  const double spans[] = {1e-12, 1e-3, 1.0, 8.0, 50.0, 511.0, 760.0};
  for (std::size_t i = 0; i < kCount; ++i) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    const double u = static_cast<double>(s >> 11) * 0x1.0p-53;
    x[i] = (i % 2 ? -u : u) * spans[i / 2 % 7];
  }
  const double edges[] = {0.0,   -0.0,   0x1.0p-54, -0x1.0p-54, 0x1.fffffffffffffp-55, 0x1.0p-1074, 511.99999,
                          512.0, -512.0, -708.5,    -745.2,     -746.0,                709.78,      710.0,
                          HUGE_VAL, -HUGE_VAL, std::nan("")};
  std::memcpy(x.data(), edges, sizeof edges);
  kernel::ExpAvx2Fma(GlibcExpTable(), x.data(), y.data(), kCount);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < kCount; ++i) {
    const double e = std::exp(x[i]);
    if (Bits(y[i]) != Bits(e) && differ++ < 10) ADD_FAILURE() << "exp(" << x[i] << "): " << y[i] << " against " << e;
  }
  EXPECT_EQ(differ, 0u);
}
#endif

}  // namespace
}  // namespace haulsim
