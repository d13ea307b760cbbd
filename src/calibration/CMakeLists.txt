# haulsim::calibration — fits model parameters to measured tests with Ceres (and Eigen).
find_package(Ceres REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
add_library(haulsim_calibration test_model.cc calibrate.cc fit_file.cc)
add_library(haulsim::calibration ALIAS haulsim_calibration)
target_include_directories(haulsim_calibration PUBLIC ${PROJECT_SOURCE_DIR}/src)
# the Sobol points of the multi-start come from the sweep's design module
target_link_libraries(haulsim_calibration PUBLIC haulsim::io PRIVATE haulsim::sweep Ceres::ceres Eigen3::Eigen
                                                                      OpenMP::OpenMP_CXX)
haulsim_warnings(haulsim_calibration)
