# Every command of the CLI as a library (seqalloc_app), so the Python module runs the very same
# code as `seqalloc run` and `seqalloc export`; the executable is main.cpp over it.
add_library(seqalloc_app STATIC cli.cpp no_overwrite.cpp policy_options.cpp cmd_run.cpp cmd_optimum.cpp cmd_bounds.cpp
  cmd_policies.cpp cmd_train.cpp cmd_keys.cpp cmd_export.cpp
  campaign_exec.cpp cmd_merge.cpp cmd_report.cpp report.cpp report_failures.cpp report_optimum.cpp
  report_scaling.cpp run_rows.cpp
  gnuplot.cpp)
target_link_libraries(seqalloc_app PUBLIC seqalloc_core seqalloc_results nlohmann_json::nlohmann_json
                      fmt::fmt SQLiteCpp)
target_compile_definitions(seqalloc_app PUBLIC SEQALLOC_VERSION_STRING="${PROJECT_VERSION}")
seqalloc_warnings(seqalloc_app)

# cmd_campaign.cpp (and its --slurm-array writer) is compiled with the executable: its --mpi depends on MPI being found.
add_executable(seqalloc main.cpp cmd_campaign.cpp slurm_script.cpp)
target_link_libraries(seqalloc PRIVATE seqalloc_app)
set_target_properties(seqalloc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
seqalloc_warnings(seqalloc)
# The CLI loads plugins at run time; build them with it.
add_dependencies(seqalloc seqalloc_greedy seqalloc_dqn)
# The MPI launcher only when MPI is found (the executable only: the Python module has no MPI).
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  message(STATUS "MPI found: seqalloc campaign --mpi is built")
  target_sources(seqalloc PRIVATE campaign_mpi.cpp)
  target_link_libraries(seqalloc PRIVATE MPI::MPI_CXX)
  target_compile_definitions(seqalloc PRIVATE SEQALLOC_HAVE_MPI=1)
endif()
