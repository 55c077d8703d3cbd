add_executable(seqalloc main.cpp cli.cpp policy_options.cpp cmd_run.cpp cmd_bounds.cpp cmd_policies.cpp cmd_train.cpp)
target_link_libraries(seqalloc PRIVATE seqalloc_core seqalloc_results nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(seqalloc PRIVATE SEQALLOC_VERSION_STRING="${PROJECT_VERSION}")
set_target_properties(seqalloc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
seqalloc_warnings(seqalloc)
# The CLI loads plugins at run time; build them with it.
add_dependencies(seqalloc seqalloc_greedy seqalloc_dqn)
