# haulsim::sweep — designs, distributions, the parallel runner and its sweep file.
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # the QR of the SRC regression (statistics.cc)
add_library(haulsim_sweep distributions.cc design.cc plan.cc runner.cc statistics.cc failures.cc)
add_library(haulsim::sweep ALIAS haulsim_sweep)
target_include_directories(haulsim_sweep PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(haulsim_sweep PUBLIC haulsim::io PRIVATE OpenMP::OpenMP_CXX Threads::Threads Eigen3::Eigen)
haulsim_warnings(haulsim_sweep)
