find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
set(CURSES_NEED_NCURSES TRUE)
find_package(Curses REQUIRED)

# The driver's desk without the screen (key map, notches, key scripts, pacing):
# its own library, so tests/app/drive_desk_test.cc tests it without a terminal.
add_library(haulsim_drive_desk STATIC drive_desk.cc)
target_include_directories(haulsim_drive_desk PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(haulsim_drive_desk PUBLIC haulsim::engine haulsim::io)
haulsim_warnings(haulsim_drive_desk)
add_library(haulsim::drive_desk ALIAS haulsim_drive_desk)

add_executable(haulsim main.cc run_command.cc sweep_command.cc calibrate_command.cc summary.cc drive_command.cc)
target_link_libraries(haulsim PRIVATE haulsim::engine haulsim::io haulsim::sweep haulsim::calibration CLI11::CLI11
                                      haulsim::drive_desk Threads::Threads ${CURSES_LIBRARIES})
target_include_directories(haulsim PRIVATE ${CURSES_INCLUDE_DIRS})
set_target_properties(haulsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
haulsim_warnings(haulsim)
if(HAULSIM_WITH_MPI)
  # MPI lives in the app only: ranks run shards of the sweep, rank 0 merges them
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_sources(haulsim PRIVATE mpi_sweep.cc)
  target_link_libraries(haulsim PRIVATE MPI::MPI_CXX)
  target_compile_definitions(haulsim PRIVATE HAULSIM_WITH_MPI=1)
endif()
