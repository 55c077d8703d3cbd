add_executable(bench_kernel bench_kernel.cpp)
target_link_libraries(bench_kernel PRIVATE seqalloc_core benchmark::benchmark)
target_compile_definitions(bench_kernel PRIVATE SEQALLOC_BENCH_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_kernel seqalloc_greedy)
seqalloc_warnings(bench_kernel)

# Communication protocols: round latency vs n_r, ALOHA throughput.
add_executable(bench_comm bench_comm.cpp)
target_link_libraries(bench_comm PRIVATE seqalloc_comm benchmark::benchmark)
seqalloc_warnings(bench_comm)

# Rollout policy: sandbox/clone cost, decision time vs n_r and k.
add_executable(bench_rollout bench_rollout.cpp)
target_link_libraries(bench_rollout PRIVATE seqalloc_core benchmark::benchmark)
target_compile_definitions(bench_rollout PRIVATE SEQALLOC_BENCH_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_rollout seqalloc_greedy seqalloc_rollout seqalloc_dqn)
target_link_libraries(bench_rollout PRIVATE ${CMAKE_DL_LIBS})
seqalloc_warnings(bench_rollout)

add_executable(bench_dqn bench_dqn.cpp)
target_link_libraries(bench_dqn PRIVATE seqalloc_core seqalloc_dqn_nn benchmark::benchmark)
target_compile_definitions(bench_dqn PRIVATE SEQALLOC_BENCH_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_dqn seqalloc_greedy seqalloc_dqn)
seqalloc_warnings(bench_dqn)
