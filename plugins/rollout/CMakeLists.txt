seqalloc_add_policy(rollout SOURCES rollout.cpp)
