add_executable(bench_kernel bench_kernel.cpp)
target_link_libraries(bench_kernel PRIVATE seqalloc_core benchmark::benchmark)
target_compile_definitions(bench_kernel PRIVATE SEQALLOC_BENCH_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_kernel seqalloc_greedy)
seqalloc_warnings(bench_kernel)

# Communication protocols (issue 5): round latency vs n_r, ALOHA throughput.
add_executable(bench_comm bench_comm.cpp)
target_link_libraries(bench_comm PRIVATE seqalloc_comm benchmark::benchmark)
seqalloc_warnings(bench_comm)
