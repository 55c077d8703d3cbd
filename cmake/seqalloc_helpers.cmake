# Helpers for seqalloc's own targets.

# Warnings on our code only (third-party headers come in as SYSTEM).
function(seqalloc_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
endfunction()

# seqalloc_add_test(NAME SOURCES a.cpp ... [LIBS ...] [LABELS ...])
# One Catch2 executable, registered with CTest as one test (its sections report inside).
function(seqalloc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE seqalloc_test_main ${T_LIBS})
  seqalloc_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT
                        "SEQALLOC_BUILD_DIR=${CMAKE_BINARY_DIR};SEQALLOC_PLUGIN_PATH=${SEQALLOC_PLUGIN_OUTPUT_DIR}")
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()
