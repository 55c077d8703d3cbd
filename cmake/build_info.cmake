# Run at every build: writes build_info.hpp only when the commit or dirtiness changed.
execute_process(COMMAND git -C ${SRC} rev-parse HEAD OUTPUT_VARIABLE SEQALLOC_GIT_COMMIT
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc1)
if(NOT rc1 EQUAL 0 OR SEQALLOC_GIT_COMMIT STREQUAL "")
  set(SEQALLOC_GIT_COMMIT "unknown")
endif()
execute_process(COMMAND git -C ${SRC} status --porcelain --untracked-files=no OUTPUT_VARIABLE dirty
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(dirty STREQUAL "")
  set(SEQALLOC_GIT_DIRTY 0)
else()
  set(SEQALLOC_GIT_DIRTY 1)
endif()
configure_file(${IN} ${OUT}.tmp @ONLY)
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
