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
  air_brake.cc)
add_library(haulsim::engine ALIAS haulsim_engine)
target_include_directories(haulsim_engine PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(haulsim_engine PUBLIC HAULSIM_VERSION="${PROJECT_VERSION}")
haulsim_warnings(haulsim_engine)
# The vectorised connection pass (connection_kernel.h), for x86-64 processors with
# AVX2, chosen at run time. No FMA contraction: it gives the scalar code's numbers.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(haulsim_engine PRIVATE connection_kernel_avx2.cc)
  set_source_files_properties(connection_kernel_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  target_compile_definitions(haulsim_engine PRIVATE HAULSIM_AVX2_KERNEL)  # engine sources only
endif()
if(HAULSIM_NATIVE)
  target_compile_options(haulsim_engine PRIVATE -march=native -ffp-contract=off)
endif()
