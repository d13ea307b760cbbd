# Benchmarks and measurement programs; never gate CI (scripts/bench.sh runs them).
add_executable(integration_study integration_study.cc)
target_link_libraries(integration_study PRIVATE haulsim::engine haulsim::io)
haulsim_warnings(integration_study)

# Per-run model build cost of a sweep against the run itself (issue: one parameter table).
add_executable(build_cost build_cost.cc)
target_link_libraries(build_cost PRIVATE haulsim::sweep)
target_compile_definitions(build_cost PRIVATE HAULSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
haulsim_warnings(build_cost)

# Derivative choices of the calibration (central/forward, fixed/adaptive), side by side.
add_executable(calibration_derivatives calibration_derivatives.cc)
target_link_libraries(calibration_derivatives PRIVATE haulsim::calibration)
target_compile_definitions(calibration_derivatives PRIVATE HAULSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
haulsim_warnings(calibration_derivatives)

# Google Benchmark micro-benchmarks: connection evaluation, right-hand side and step
# of the 112-vehicle case-study train, per-run model build (Debian libbenchmark-dev).
find_package(benchmark REQUIRED)
add_executable(micro_bench micro_bench.cc)
target_link_libraries(micro_bench PRIVATE haulsim::sweep benchmark::benchmark)
target_compile_definitions(micro_bench PRIVATE HAULSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
haulsim_warnings(micro_bench)
