# haulsim::io — scenario/route/schedule files (TOML, CSV) and HDF5 writing/reading.
find_package(tomlplusplus REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(haulsim_io
  hdf5_file.cc
  trip_file.cc
  outputs.cc
  csv.cc
  layout.cc
  parameters.cc
  measured.cc
  calibration_spec.cc
  scenario.cc
  toml_reader.cc
  study.cc)
add_library(haulsim::io ALIAS haulsim_io)
target_include_directories(haulsim_io PUBLIC ${PROJECT_SOURCE_DIR}/src PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(haulsim_io PUBLIC haulsim::engine tomlplusplus::tomlplusplus PRIVATE ${HDF5_C_LIBRARIES})
target_compile_definitions(haulsim_io PRIVATE ${HDF5_C_DEFINITIONS})
haulsim_warnings(haulsim_io)
