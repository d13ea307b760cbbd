cmake_minimum_required(VERSION 3.22)
project(haulsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HAULSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HAULSIM_BUILD_BENCHMARKS "Build bench/ programs" ON)
option(HAULSIM_WITH_MPI "Build the MPI sweep runner (Open MPI from Debian)" OFF)
option(HAULSIM_SANITIZE "Build with address+undefined sanitizers" OFF)
# The engine for the CPU it is built on (-march=native); -ffp-contract=off keeps the
# results bit-identical to a portable build (no fused multiply-adds). Off by default:
# no measurable gain on the 112-vehicle RHS, and valgrind (callgrind instruction
# counts) stops at AVX-512 instructions.
option(HAULSIM_NATIVE "Build the engine with -march=native" OFF)

# Warnings are per target (no global flags); this helper keeps them uniform.
function(haulsim_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(HAULSIM_SANITIZE)
    # Eigen stops trusting glibc's 16-byte malloc alignment under ASan and pads its
    # allocations by hand; Debian's Ceres (built without ASan) frees Eigen objects we
    # allocate with plain free(), which ASan reports as a bad free. Keep the
    # library's assumption, so both sides allocate alike.
    target_compile_definitions(${target} PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

add_subdirectory(src/engine)
add_subdirectory(src/io)
add_subdirectory(src/sweep)
add_subdirectory(src/calibration)
add_subdirectory(src/app)

if(HAULSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HAULSIM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
