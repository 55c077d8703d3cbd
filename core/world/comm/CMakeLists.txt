# seqalloc_comm: the self-contained communication models (links, loss, delay,
# communication graph, chain protocols, slotted ALOHA). Depends only on the public API
# headers (seqalloc/types.hpp, random.hpp, observation.hpp), the header-only key table
# (core/base/key_table.hpp, with fmt) and header-only Boost.Graph,
# so the kernel can link it without a cycle.
add_library(seqalloc_comm STATIC
  comm_config.cpp channel.cpp comm_graph.cpp chain_protocol.cpp aloha.cpp)
target_include_directories(seqalloc_comm PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seqalloc_comm PUBLIC seqalloc_api Boost::headers fmt::fmt)
seqalloc_warnings(seqalloc_comm)
