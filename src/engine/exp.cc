#include "engine/exp.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "engine/connection_batch.h"
#include "engine/connection_kernel.h"

namespace haulsim {

namespace {

// Fixed-point numbers of 256 bits with 248 after the point, enough to round
// 2^(k/128) and its tail to the nearest double without doubt (errors near 2^-240,
// the rounding needs 2^-110).
__extension__ typedef unsigned __int128 Wide;
struct Fixed {
  std::uint64_t w[4] = {0, 0, 0, 0};  // least significant first
};
constexpr int kPoint = 248;

Fixed FixedOne() {
  Fixed a;
  a.w[3] = std::uint64_t{1} << (kPoint - 192);
  return a;
}
bool IsZero(const Fixed& a) { return (a.w[0] | a.w[1] | a.w[2] | a.w[3]) == 0; }
Fixed Add(const Fixed& a, const Fixed& b) {
  Fixed r;
  Wide carry = 0;
  for (int i = 0; i < 4; ++i) {
    carry += static_cast<Wide>(a.w[i]) + b.w[i];
    r.w[i] = static_cast<std::uint64_t>(carry);
    carry >>= 64;
  }
  return r;
}
Fixed Subtract(const Fixed& a, const Fixed& b) {  // a >= b
  Fixed r;
  std::uint64_t borrow = 0;
  for (int i = 0; i < 4; ++i) {
    const Wide t = static_cast<Wide>(a.w[i]) - b.w[i] - borrow;
    r.w[i] = static_cast<std::uint64_t>(t);
    borrow = (t >> 64) != 0 ? 1 : 0;
  }
  return r;
}
bool Less(const Fixed& a, const Fixed& b) {
  for (int i = 3; i >= 0; --i)
    if (a.w[i] != b.w[i]) return a.w[i] < b.w[i];
  return false;
}
Fixed Divide(const Fixed& a, std::uint64_t d, std::uint64_t* remainder = nullptr) {  // truncated
  Fixed q;
  Wide r = 0;
  for (int i = 3; i >= 0; --i) {
    const Wide cur = (r << 64) | a.w[i];
    q.w[i] = static_cast<std::uint64_t>(cur / d);
    r = cur % d;
  }
  if (remainder) *remainder = static_cast<std::uint64_t>(r);
  return q;
}
Fixed Shift(const Fixed& a, int s) {  // a * 2^s, bits shifted out are dropped
  Fixed r;
  const int limbs = (s < 0 ? -s : s) / 64, bits = (s < 0 ? -s : s) % 64;
  for (int i = 0; i < 4; ++i) {
    const int j = s >= 0 ? i - limbs : i + limbs;
    if (j < 0 || j > 3) continue;
    if (s >= 0) {
      r.w[i] = a.w[j] << bits;
      if (bits && j >= 1) r.w[i] |= a.w[j - 1] >> (64 - bits);
    } else {
      r.w[i] = a.w[j] >> bits;
      if (bits && j <= 2) r.w[i] |= a.w[j + 1] << (64 - bits);
    }
  }
  return r;
}
Fixed Multiply(const Fixed& a, const Fixed& b) {  // truncated
  std::uint64_t p[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    Wide carry = 0;
    for (int j = 0; j < 4; ++j) {
      carry += static_cast<Wide>(a.w[i]) * b.w[j] + p[i + j];
      p[i + j] = static_cast<std::uint64_t>(carry);
      carry >>= 64;
    }
    p[i + 4] = static_cast<std::uint64_t>(carry);
  }
  Fixed r;
  constexpr int limbs = kPoint / 64, bits = kPoint % 64;
  for (int i = 0; i < 4; ++i) r.w[i] = (p[i + limbs] >> bits) | (bits ? p[i + limbs + 1] << (64 - bits) : 0);
  return r;
}
bool Bit(const Fixed& a, int i) { return i >= 0 && ((a.w[i / 64] >> (i % 64)) & 1) != 0; }

// a rounded to the nearest double, ties to even; `inexact` says that a was itself cut
// short (nonzero bits below it). a must hold more than 54 significant bits.
double Nearest(const Fixed& a, bool inexact) {
  int top = 255;
  while (top >= 0 && !Bit(a, top)) --top;
  const int s = top - 52;
  std::uint64_t mantissa = Shift(a, -s).w[0];
  bool below = inexact;
  for (int i = 0; i < s - 1 && !below; ++i) below = Bit(a, i);
  if (Bit(a, s - 1) && (below || (mantissa & 1) != 0)) ++mantissa;
  return std::ldexp(static_cast<double>(mantissa), s - kPoint);
}

std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// glibc's table for exp (2018 on): for k = 0..127, with H_k = 2^(k/128) rounded to the
// nearest double and T_k = 2^(k/128) / H_k - 1 rounded to the nearest double, entry
// 2k holds the bits of T_k and entry 2k + 1 the bits of H_k less k * 2^45 (the
// exponent that the reduction's integer part adds back). Computed here in fixed
// point: ln 2 = 2 atanh(1/3), 2^(1/128) by its Taylor series, and the powers by
// multiplication.
struct ExpTable {
  std::uint64_t entries[256];
  ExpTable() {
    const Fixed one = FixedOne();
    Fixed ln2, term = Divide(one, 3);
    for (std::uint64_t j = 0; !IsZero(term); ++j) {
      ln2 = Add(ln2, Divide(term, 2 * j + 1));
      term = Divide(term, 9);
    }
    ln2 = Add(ln2, ln2);
    const Fixed y = Shift(ln2, -7);
    Fixed root = one;  // 2^(1/128) = exp(ln 2 / 128)
    term = one;
    for (std::uint64_t j = 1; !IsZero(term); ++j) {
      term = Divide(Multiply(term, y), j);
      root = Add(root, term);
    }
    Fixed power = one;  // 2^(k/128)
    for (std::uint64_t k = 0; k < 128; ++k) {
      const double H = Nearest(power, false);
      const std::uint64_t mantissa = static_cast<std::uint64_t>(std::ldexp(H, 52));
      Fixed h;
      h.w[0] = mantissa;
      h = Shift(h, kPoint - 52);
      const bool negative = Less(power, h);
      const Fixed tail = negative ? Subtract(h, power) : Subtract(power, h);
      std::uint64_t remainder = 0;
      const double T = Nearest(Divide(Shift(tail, 52), mantissa, &remainder), remainder != 0);
      entries[2 * k] = Bits(negative ? -T : T);
      entries[2 * k + 1] = Bits(H) - (k << 45);
      power = Multiply(power, root);
    }
  }
};

#if defined(HAULSIM_AVX2_KERNEL)
// The four-lane exp against Exp on arguments over its whole range, both signs, every
// table entry, the edges of glibc's fast path and the values it hands to its slow one.
bool VectorExpMatches(const std::uint64_t* table) {
  constexpr std::size_t kCount = 4096;
  std::vector<double> x(kCount), y(kCount);
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  for (std::size_t i = 0; i < kCount; ++i) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    const double u = static_cast<double>(s >> 11) * 0x1.0p-53;  // [0, 1)
    const double span[] = {1e-3, 1.0, 30.0, 520.0, 760.0};
    x[i] = (i % 2 ? -u : u) * span[i / 2 % 5];
  }
  const double edges[] = {0.0, -0.0, 0x1.0p-60, -0x1.0p-54, 0x1.0p-54, 511.9, -512.0, -745.2, 709.8, 710.0};
  for (std::size_t i = 0; i < sizeof edges / sizeof edges[0]; ++i) x[i] = edges[i];
  x[kCount - 1] = std::nan("");
  x[kCount - 2] = -HUGE_VAL;
  kernel::ExpAvx2Fma(table, x.data(), y.data(), kCount);
  for (std::size_t i = 0; i < kCount; ++i)
    if (Bits(y[i]) != Bits(Exp(x[i]))) return false;
  return true;
}

bool HasAvx2Fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

}  // namespace

const std::uint64_t* GlibcExpTable() {
  static const ExpTable table;
  return table.entries;
}

bool ExpVectorised() {
#if defined(HAULSIM_AVX2_KERNEL)
  static const bool ok = HasAvx2Fma() && VectorExpMatches(GlibcExpTable());
  return ok && ConnectionKernelVectorised();
#else
  return false;
#endif
}

}  // namespace haulsim
