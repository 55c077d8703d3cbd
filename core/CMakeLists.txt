# The kernel side of seqalloc, one static library per layer; a layer links only the ones
# below it, so a wrong-way include fails to link:
#
#   base/      header-only, under everything: the key tables and InputError, the world's
#              stream keys
#   world/     the world's models: communication (comm/, its own library), robot failures
#   kernel/    the discrete-event simulation, its event queue, decision rounds, task field,
#              lower bounds
#   config/    scenarios (key tables, INI files, validation) and the SHA-256 of identities
#   runtime/   the plugin loader, the host given to policies, the batch runner, training runs
#   optimum/   the exact optimum of small pipelines: branch and bound over Simulation copies
#   campaign/  campaign files: read, merge, plan, expand into runs
#
# Internal headers are included as "core/<layer>/..."; the public plugin API
# as <seqalloc/...> (include/seqalloc/).
# The world's communication models: a library of their own (core/world/comm/CMakeLists.txt).
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/world/comm)

add_library(seqalloc_kernel STATIC
  kernel/task_field.cpp kernel/lower_bounds.cpp kernel/simulation.cpp kernel/run_state.cpp
  kernel/failures.cpp kernel/decision_rounds.cpp kernel/next_decision.cpp
  kernel/protocol_layer.cpp kernel/policy_streams.cpp)
target_include_directories(seqalloc_kernel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seqalloc_kernel PUBLIC seqalloc_api seqalloc_comm fmt::fmt PRIVATE OpenSSL::Crypto)

add_library(seqalloc_config STATIC config/scenario.cpp config/scenario_io.cpp config/ini.cpp config/sha256.cpp)
target_include_directories(seqalloc_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seqalloc_config PUBLIC seqalloc_api seqalloc_comm Boost::program_options fmt::fmt
                      PRIVATE OpenSSL::Crypto)

add_library(seqalloc_runtime STATIC
  runtime/plugin_loader.cpp runtime/host_impl.cpp runtime/batch_runner.cpp runtime/experience.cpp
  runtime/stepper.cpp runtime/run_setup.cpp)
target_link_libraries(seqalloc_runtime PUBLIC seqalloc_kernel seqalloc_config
                      PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)

# The exact clairvoyant optimum of small pipelines (seqalloc optimum, docs/optimum.md).
add_library(seqalloc_optimum STATIC optimum/optimum.cpp)
target_link_libraries(seqalloc_optimum PUBLIC seqalloc_runtime)

add_library(seqalloc_campaign STATIC campaign/campaign.cpp)
target_link_libraries(seqalloc_campaign PUBLIC seqalloc_config)

foreach(layer kernel config runtime optimum campaign)
  seqalloc_warnings(seqalloc_${layer})
endforeach()

# Everything above, for the CLI, the store, tests and benchmarks.
add_library(seqalloc_core INTERFACE)
target_link_libraries(seqalloc_core INTERFACE seqalloc_runtime seqalloc_optimum seqalloc_campaign)
