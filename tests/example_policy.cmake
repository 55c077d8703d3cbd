# Builds examples/lazy_policy out of tree against the public API, then runs it.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC}/examples/lazy_policy -B ${WORK} -DCMAKE_BUILD_TYPE=Release
                        -DSEQALLOC_DIR=${SRC} RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure of the example policy failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "build of the example policy failed: ${out}")
endif()
execute_process(COMMAND ${CLI} run --scenario ${SRC}/scenarios/case1.ini --policy ${WORK}/seqalloc_lazy.so
                        --runs 3 --no-store --json RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "\"policy\":\"lazy\"")
  message(FATAL_ERROR "running the example policy failed (${rc}): ${out} ${err}")
endif()
message(STATUS "example policy: ${out}")
