add_library(seqalloc_test_main STATIC test_main.cpp)
target_link_libraries(seqalloc_test_main PUBLIC Catch2::Catch2 seqalloc_core seqalloc_results)
target_include_directories(seqalloc_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

seqalloc_add_test(test_random SOURCES test_random.cpp)
target_compile_definitions(seqalloc_test_main PUBLIC SEQALLOC_TEST_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}"
                           SEQALLOC_TEST_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(seqalloc_test_main seqalloc_greedy)

# Broken plugins for the loader's error paths (never installed; kept out of the plugin folder).
add_library(test_plugin_no_entry MODULE plugins/no_entry.cpp)
add_library(test_plugin_bad_version MODULE plugins/bad_version.cpp)
target_link_libraries(test_plugin_bad_version PRIVATE seqalloc_api)
add_library(test_plugin_old_abi MODULE plugins/old_abi.cpp)
target_link_libraries(test_plugin_old_abi PRIVATE seqalloc_api)
seqalloc_add_policy(throws SOURCES plugins/throws.cpp)
seqalloc_add_policy(idle SOURCES plugins/idle.cpp)
set(_test_plugin_dir ${CMAKE_BINARY_DIR}/test-plugins)
set_target_properties(test_plugin_no_entry test_plugin_bad_version test_plugin_old_abi seqalloc_throws seqalloc_idle
                      PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${_test_plugin_dir})

seqalloc_add_test(test_bounds SOURCES test_bounds.cpp)
seqalloc_add_test(test_simulation SOURCES test_simulation.cpp)
seqalloc_add_test(test_run_state SOURCES test_run_state.cpp)
seqalloc_add_test(test_observation SOURCES test_observation.cpp)
seqalloc_add_test(test_determinism SOURCES test_determinism.cpp)
seqalloc_add_test(test_cli SOURCES test_cli.cpp LIBS SQLiteCpp SQLite::SQLite3 nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE SEQALLOC_TEST_BROKEN_PLUGIN_DIR="${_test_plugin_dir}"
                           SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli seqalloc test_plugin_no_entry test_plugin_bad_version test_plugin_old_abi seqalloc_throws
                 seqalloc_idle seqalloc_rollout seqalloc_dqn)

# The out-of-tree example policy: configure and build it as a user would, then run it.
add_test(NAME example_policy_out_of_tree
         COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_BINARY_DIR}/example-policy
                 -DCLI=$<TARGET_FILE:seqalloc> -P ${CMAKE_CURRENT_SOURCE_DIR}/example_policy.cmake)

add_test(NAME docs_plugins_verbatim COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/doc_plugins.cmake)

# Communication models: self-contained, on seqalloc_comm only.
seqalloc_add_test(test_comm_links SOURCES test_comm_links.cpp LIBS seqalloc_comm LABELS comm)
seqalloc_add_test(test_comm_graph SOURCES test_comm_graph.cpp LIBS seqalloc_comm LABELS comm)
seqalloc_add_test(test_comm_chain SOURCES test_comm_chain.cpp LIBS seqalloc_comm LABELS comm)
seqalloc_add_test(test_comm_aloha SOURCES test_comm_aloha.cpp LIBS seqalloc_comm LABELS comm)
seqalloc_add_test(test_sandbox SOURCES test_sandbox.cpp)
add_dependencies(test_sandbox test_plugin_old_abi seqalloc_greedy)
# Campaigns, merge, resume, report. The CLI tests run build/seqalloc.
seqalloc_add_test(test_campaign SOURCES test_campaign.cpp LIBS SQLiteCpp)
target_compile_definitions(test_campaign PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_campaign seqalloc)
add_test(NAME campaign_slurm_script COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_script_test.sh
         $<TARGET_FILE:seqalloc> ${PROJECT_SOURCE_DIR}/scenarios/case1.ini)
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME campaign_mpi COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/campaign_mpi_test.sh ${MPIEXEC_EXECUTABLE}
           $<TARGET_FILE:seqalloc> ${PROJECT_SOURCE_DIR}/scenarios/case1.ini)
endif()

# DQN plugin.
foreach(_t test_dqn_nn test_dqn_policy test_learning)
  seqalloc_add_test(${_t} SOURCES ${_t}.cpp LIBS seqalloc_dqn_nn)
  target_compile_definitions(${_t} PRIVATE SEQALLOC_DQN_PLUGIN="$<TARGET_FILE:seqalloc_dqn>"
                             SEQALLOC_GREEDY_PLUGIN="$<TARGET_FILE:seqalloc_greedy>")
  add_dependencies(${_t} seqalloc_dqn seqalloc_greedy)
endforeach()
add_dependencies(test_learning seqalloc_rollout)

# Rollout plugin.
seqalloc_add_test(test_rollout SOURCES test_rollout.cpp)
add_dependencies(test_rollout seqalloc_rollout seqalloc_greedy)
seqalloc_add_test(test_partition SOURCES test_partition.cpp)
add_dependencies(test_partition seqalloc_rollout seqalloc_greedy)
seqalloc_add_test(test_protocol SOURCES test_protocol.cpp)
seqalloc_add_test(test_failure_protocol SOURCES test_failure_protocol.cpp)
add_dependencies(test_failure_protocol seqalloc_rollout seqalloc_greedy)
seqalloc_add_test(test_stepper SOURCES test_stepper.cpp)
# One way to start a run (run_setup), one way to step it (NextDecision), finish_action.
seqalloc_add_test(test_run_start SOURCES test_run_start.cpp)
add_dependencies(test_run_start seqalloc_greedy)
seqalloc_add_test(test_optimum SOURCES test_optimum.cpp LIBS SQLiteCpp)
add_dependencies(test_optimum seqalloc seqalloc_greedy)
seqalloc_add_test(test_failures SOURCES test_failures.cpp)
add_dependencies(test_failures seqalloc_greedy)
# No policy can regenerate the hidden loads: an attacking plugin on the public API only.
seqalloc_add_policy(peek SOURCES plugins/peek.cpp)
set_target_properties(seqalloc_peek PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_test_plugin_dir})
seqalloc_add_test(test_peek SOURCES test_peek.cpp)
target_compile_definitions(test_peek PRIVATE SEQALLOC_PEEK_PLUGIN="$<TARGET_FILE:seqalloc_peek>")
add_dependencies(test_peek seqalloc_peek)
add_dependencies(test_protocol seqalloc_rollout)

seqalloc_add_test(test_report SOURCES test_report.cpp LIBS seqalloc_results SQLiteCpp)
target_compile_definitions(test_report PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_report seqalloc)
# The report's reader of the run columns (app/run_rows), against every schema version.
seqalloc_add_test(test_run_rows SOURCES test_run_rows.cpp LIBS seqalloc_app SQLiteCpp)
target_compile_definitions(test_run_rows PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Scenario and communication key tables.
seqalloc_add_test(test_keys SOURCES test_keys.cpp)
target_compile_definitions(test_keys PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Policy options read numbers as the key tables do; the plugin descriptor's frozen layout.
seqalloc_add_test(test_policy_options SOURCES test_policy_options.cpp)
seqalloc_add_test(test_plugin_abi SOURCES test_plugin_abi.cpp)
# The folders are layers (tests/layers.cmake says which may include which).
add_test(NAME include_layers COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)
# ... and that check refuses a planted wrong-way include in every kind of folder (python/, bench/,
# plugins/, core/, results/, app/).
add_test(NAME include_layers_planted COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
  -DWORK=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers_check.cmake)
# Every C++ file as .clang-format has it (clang-format 14, Debian 12; scripts/setup.sh installs it).
find_program(SEQALLOC_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(SEQALLOC_CLANG_FORMAT)
  file(GLOB_RECURSE _formatted CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/core/*.?pp ${PROJECT_SOURCE_DIR}/include/*.?pp
       ${PROJECT_SOURCE_DIR}/plugins/*.?pp ${PROJECT_SOURCE_DIR}/app/*.?pp ${PROJECT_SOURCE_DIR}/results/*.?pp
       ${PROJECT_SOURCE_DIR}/tests/*.?pp ${PROJECT_SOURCE_DIR}/bench/*.?pp ${PROJECT_SOURCE_DIR}/examples/*.?pp
       ${PROJECT_SOURCE_DIR}/python/*.?pp)
  add_test(NAME clang_format COMMAND ${SEQALLOC_CLANG_FORMAT} --dry-run -Werror ${_formatted})
endif()
# The results database: typed parameters, provenance, version-1 files, plugin folders, queries.
# The batch of stored runs that `seqalloc run` and seqalloc.run call (results/run_batch.hpp).
seqalloc_add_test(test_run_batch SOURCES test_run_batch.cpp LIBS seqalloc_results SQLiteCpp)
seqalloc_add_test(test_store SOURCES test_store.cpp LIBS seqalloc_results SQLiteCpp SQLite::SQLite3)
target_compile_definitions(test_store PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_store seqalloc seqalloc_rollout seqalloc_dqn)
# Every bad input refused (docs/bad_input.md), and the file parsers under mutation; both run
# build/seqalloc hundreds of times (tests/spawn.hpp).
seqalloc_add_test(test_bad_input SOURCES test_bad_input.cpp LIBS SQLiteCpp seqalloc_dqn_nn)
target_compile_definitions(test_bad_input PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           SEQALLOC_GREEDY_PLUGIN="$<TARGET_FILE:seqalloc_greedy>")
add_dependencies(test_bad_input seqalloc seqalloc_greedy seqalloc_rollout seqalloc_dqn)
seqalloc_add_test(test_fuzz_input SOURCES test_fuzz_input.cpp)
target_compile_definitions(test_fuzz_input PRIVATE SEQALLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_fuzz_input seqalloc seqalloc_greedy seqalloc_rollout seqalloc_dqn)

# The Python package's tests (pytest): the environment against the kernel's runs, the python
# plugin, seqalloc.run / read_results / export against the CLI and the SQL (python/tests/).
# With the real PettingZoo and Gymnasium of ../shared/pydeps when they are there (conftest.py;
# test_pettingzoo_real.py is skipped with its reason, -rs, when not); python_pytest_fallback
# runs the environment's tests without them (seqalloc.spaces, a plain base class).
if(TARGET seqalloc_python_core)
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_pytest PROPERTIES LABELS python ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SEQALLOC_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python_pytest_fallback
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${PROJECT_SOURCE_DIR}/python/tests/test_edges.py ${PROJECT_SOURCE_DIR}/python/tests/test_env.py)
  set_tests_properties(python_pytest_fallback PROPERTIES LABELS python ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SEQALLOC_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;SEQALLOC_PYDEPS=none")
endif()
# The python plugin's rule for what goes on sys.path (plugins/python/trusted_folder.hpp).
seqalloc_add_test(test_python_path SOURCES test_python_path.cpp)

# The per-run proven bound against every shipped policy (docs/model.md, "A bound for every run").
seqalloc_add_test(test_instance_bound SOURCES test_instance_bound.cpp LIBS seqalloc_dqn_nn)
target_compile_definitions(test_instance_bound PRIVATE SEQALLOC_DQN_PLUGIN="$<TARGET_FILE:seqalloc_dqn>")
add_dependencies(test_instance_bound seqalloc_dqn seqalloc_greedy seqalloc_rollout)

# The comparison harness (scripts/compare_builds.py, docs/results.md "Comparing two builds"), so
# the script cannot rot: --quick of this build against itself (exit 0), and against itself
# behind a wrapper that changes case 2 and refuses ALOHA (exit 1, those two reported). ~10 s
# each, label harness; not in the sanitizer build (it checks the script, not memory).
if(NOT SEQALLOC_SANITIZE AND EXISTS /usr/bin/python3)
  add_test(NAME compare_builds_self
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/compare_builds.py --quick
                   $<TARGET_FILE_DIR:seqalloc> $<TARGET_FILE_DIR:seqalloc>)
  add_test(NAME compare_builds_detects
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_builds_detects.py
                   ${PROJECT_SOURCE_DIR}/scripts/compare_builds.py $<TARGET_FILE_DIR:seqalloc>)
  set_tests_properties(compare_builds_self compare_builds_detects PROPERTIES LABELS harness
                       TIMEOUT 120 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()
