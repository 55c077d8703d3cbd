# The simulation kernel. Internal headers are included as "core/...", "events/...";
# the public plugin API as <seqalloc/...>.
add_library(seqalloc_core STATIC
  scenario.cpp scenario_io.cpp ini.cpp task_field.cpp lower_bounds.cpp simulation.cpp
  plugin_loader.cpp batch_runner.cpp sha256.cpp host_impl.cpp decision_rounds.cpp protocol_layer.cpp
  experience.cpp)
target_include_directories(seqalloc_core PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/core/include)
target_link_libraries(seqalloc_core PUBLIC seqalloc_api seqalloc_comm Boost::program_options fmt::fmt
                      PRIVATE OpenSSL::Crypto ${CMAKE_DL_LIBS} Threads::Threads)
seqalloc_warnings(seqalloc_core)
# Campaign files (issue 6).
target_sources(seqalloc_core PRIVATE campaign.cpp)
