seqalloc_add_policy(greedy SOURCES greedy.cpp)
