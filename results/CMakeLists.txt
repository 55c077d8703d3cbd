# SQLite result store. The schema lives in schema.sql and views.sql and is compiled in.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema.sql SEQALLOC_SCHEMA_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/views.sql SEQALLOC_VIEWS_SQL)
configure_file(schema_sql.hpp.in ${CMAKE_BINARY_DIR}/generated/results/schema_sql.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS schema.sql views.sql)

add_custom_target(seqalloc_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/build_info.hpp.in
          -DOUT=${CMAKE_BINARY_DIR}/generated/results/build_info.hpp
          "-DCMAKE_CXX_COMPILER_ID=${CMAKE_CXX_COMPILER_ID}" "-DCMAKE_CXX_COMPILER_VERSION=${CMAKE_CXX_COMPILER_VERSION}"
          "-DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}" "-DPROJECT_VERSION=${PROJECT_VERSION}"
          -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/results/build_info.hpp
  COMMENT "Recording git commit for provenance")

add_library(seqalloc_results STATIC result_store.cpp experience_store.cpp)
add_dependencies(seqalloc_results seqalloc_build_info)
target_include_directories(seqalloc_results PUBLIC ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(seqalloc_results PUBLIC seqalloc_core PRIVATE SQLiteCpp SQLite::SQLite3 fmt::fmt)
seqalloc_warnings(seqalloc_results)
# Campaign bookkeeping, merge and report.
target_sources(seqalloc_results PRIVATE campaign_store.cpp db_files.cpp merge.cpp wide_table.cpp
  store_target.cpp run_batch.cpp)
