# haulsim::engine — the physics. No OpenMP, HDF5, Ceres or file parsing here.
add_library(haulsim_engine
  piecewise_linear.cc
  draft_gear.cc
  forces.cc
  route.cc
  controls.cc
  driver.cc
  train_model.cc
  simulation.cc
  integrator.cc
  air_brake.cc)
add_library(haulsim::engine ALIAS haulsim_engine)
target_include_directories(haulsim_engine PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(haulsim_engine PUBLIC HAULSIM_VERSION="${PROJECT_VERSION}")
haulsim_warnings(haulsim_engine)
if(HAULSIM_NATIVE)
  target_compile_options(haulsim_engine PRIVATE -march=native -ffp-contract=off)
endif()
