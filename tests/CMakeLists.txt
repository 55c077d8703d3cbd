add_library(seqalloc_test_main STATIC test_main.cpp)
target_link_libraries(seqalloc_test_main PUBLIC Catch2::Catch2 seqalloc_core seqalloc_results)
target_include_directories(seqalloc_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

seqalloc_add_test(test_random SOURCES test_random.cpp)
