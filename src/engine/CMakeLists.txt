# haulsim::engine — the physics. No OpenMP, HDF5, Ceres or file parsing here.
add_library(haulsim_engine
  piecewise_linear.cc
  draft_gear.cc
  connection_batch.cc
  forces.cc
  route.cc
  controls.cc
  driver.cc
  train_model.cc
  simulation.cc
  integrator.cc
  chain_solver.cc
  air_brake.cc
  exp.cc)
add_library(haulsim::engine ALIAS haulsim_engine)
target_include_directories(haulsim_engine PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(haulsim_engine PUBLIC HAULSIM_VERSION="${PROJECT_VERSION}")
haulsim_warnings(haulsim_engine)
# The vectorised connection pass (connection_kernel.h), for x86-64 processors with
# AVX2, chosen at run time. No FMA contraction: it gives the scalar code's numbers.
# Its four-lane exp is compiled for FMA too (a target attribute) and runs only on
# processors with FMA, where it gives glibc's exp to the bit (exp.h, exp.cc).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(haulsim_engine PRIVATE connection_kernel_avx2.cc)
  set_source_files_properties(connection_kernel_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  target_compile_definitions(haulsim_engine PRIVATE HAULSIM_AVX2_KERNEL)  # engine sources only
endif()
if(HAULSIM_NATIVE)
  target_compile_options(haulsim_engine PRIVATE -march=native -ffp-contract=off)
endif()
# glibc's exp costs a third more through the wrapper that sets errno than the function
# the wrapper calls, which glibc also exports (as __exp_finite). The engine (exp.h:
# the Stribeck term, the air brake's cylinder pressures) calls that function where it
# links, runs and gives exp's results to the bit on this machine; anywhere else it
# calls std::exp.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_QUIET ON)
check_cxx_source_runs([=[
#include <cmath>
#include <cstdint>
#include <cstring>
extern "C" double haulsim_glibc_exp_core(double);
__asm__(".symver haulsim_glibc_exp_core,__exp_finite@GLIBC_2.15");
int main() {
  std::uint64_t s = 88172645463325252ull;
  for (int k = 0; k < 1000000; ++k) {
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    const double x = -static_cast<double>(s >> 11) * 0x1.0p-53 * (k % 2 ? 20.0 : 800.0);
    const double a = std::exp(x), b = haulsim_glibc_exp_core(x);
    if (std::memcmp(&a, &b, sizeof a) != 0) return 1;
  }
  return 0;
}
]=] HAULSIM_GLIBC_EXP_CORE)
unset(CMAKE_REQUIRED_QUIET)
if(HAULSIM_GLIBC_EXP_CORE)
  target_compile_definitions(haulsim_engine PRIVATE HAULSIM_GLIBC_EXP_CORE)  # engine/exp.h
endif()
