// exp(x), the same number as std::exp to the bit, without the cost of glibc's errno
// wrapper where the build found that possible. glibc's exp is a wrapper around the
// function doing the work, which it then checks for overflow to set errno; glibc also
// exports that function itself, as __exp_finite. src/engine/CMakeLists.txt checks at
// configure time that it links, runs and gives std::exp's result to the bit, and only
// then defines HAULSIM_GLIBC_EXP_CORE for the engine's sources. Callers never read
// errno. For the engine's own sources only (the definition must be the same in all).
#pragma once

#include <cmath>
#include <cstdint>

#if defined(HAULSIM_GLIBC_EXP_CORE)
extern "C" double haulsim_glibc_exp_core(double);
__asm__(".symver haulsim_glibc_exp_core,__exp_finite@GLIBC_2.15");
#endif

namespace haulsim {

inline double Exp(double x) {
#if defined(HAULSIM_GLIBC_EXP_CORE)
  return haulsim_glibc_exp_core(x);
#else
  return std::exp(x);
#endif
}

// glibc's table for exp, computed afresh (exp.cc): 256 entries, for the four-lane exp.
const std::uint64_t* GlibcExpTable();

// True when the kernels compute exp four lanes at a time (kernel::ExpAvx2Fma): on an
// x86-64 processor with AVX2 and FMA, where glibc's exp runs its FMA code, once a
// check on 4,096 arguments has found every lane equal to Exp() to the bit; and not
// when the one-by-one kernels are asked for (UseScalarConnectionKernels).
bool ExpVectorised();

}  // namespace haulsim
