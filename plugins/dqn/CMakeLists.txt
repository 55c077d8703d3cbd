# The DQN policy (§IV). The network and model-file code is a static library so the
# tests and benchmarks use exactly what the plugin uses.
add_library(seqalloc_dqn_nn STATIC nn/mlp.cpp model.cpp)
target_include_directories(seqalloc_dqn_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seqalloc_dqn_nn PUBLIC seqalloc_api Eigen3::Eigen)
set_target_properties(seqalloc_dqn_nn PROPERTIES POSITION_INDEPENDENT_CODE ON)
seqalloc_warnings(seqalloc_dqn_nn)

seqalloc_add_policy(dqn SOURCES dqn.cpp train.cpp LIBS seqalloc_dqn_nn Eigen3::Eigen)
