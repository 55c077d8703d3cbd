# The layers check (tests/layers.cmake) fails on a wrong-way include: a copy of the tree passes,
# and each include planted below makes it fail, naming the file and the include. Among them the
# two python/ had (app/cli.hpp, a plugin's private header), bench/ reaching app/ and results/, a
# plugin reaching the core or another plugin, and the core reaching up.
# Run as: cmake -DSRC=<source tree> -DWORK=<scratch folder> -P layers_check.cmake
set(tree ${WORK}/layers_tree)
file(REMOVE_RECURSE ${tree})
foreach(d include core results app python bench plugins examples)
  file(COPY ${SRC}/${d} DESTINATION ${tree})
endforeach()

function(run_check rc_var out_var)
  execute_process(COMMAND ${CMAKE_COMMAND} -DSRC=${tree} -P ${SRC}/tests/layers.cmake
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(${rc_var} ${rc} PARENT_SCOPE)
  set(${out_var} "${out}${err}" PARENT_SCOPE)
endfunction()

run_check(rc out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the unchanged copy of the tree fails the layers check:\n${out}")
endif()

set(plants
  "python/src/module.cpp|app/cli.hpp"
  "python/src/py_engine.cpp|plugins/dqn/model.hpp"
  "python/src/py_engine.cpp|model.hpp"
  "bench/bench_kernel.cpp|app/cli.hpp"
  "bench/bench_dqn.cpp|results/result_store.hpp"
  "bench/bench_rollout.cpp|plugins/rollout/neighbourhood.hpp"
  "plugins/rollout/rollout.cpp|core/kernel/simulation.hpp"
  "plugins/rollout/rollout.cpp|../dqn/model.hpp"
  "plugins/rollout/rollout.cpp|python/src/py_bindings.hpp"
  "plugins/dqn/model.hpp|neighbourhood.hpp"
  "core/kernel/simulation.hpp|results/result_store.hpp"
  "core/world/comm/channel.cpp|core/kernel/simulation.hpp"
  "core/base/key_table.hpp|core/world/comm/comm_config.hpp"
  "core/config/scenario.hpp|core/kernel/simulation.hpp"
  "results/run_batch.cpp|app/cli.hpp"
  "app/cli.cpp|python/src/py_bindings.hpp"
  "bench/bench_kernel.cpp|<app/cli.hpp>"
  "python/src/module.cpp|<plugins/dqn/model.hpp>"
  "examples/lazy_policy/lazy.cpp|core/kernel/simulation.hpp"
  "examples/lazy_policy/lazy.cpp|<core/runtime/host_impl.hpp>")
set(count 0)
foreach(plant IN LISTS plants)
  string(REPLACE "|" ";" parts "${plant}")
  list(GET parts 0 file)
  list(GET parts 1 inc)
  # <path> plants the angle-bracket form, anything else the quoted one.
  if(inc MATCHES "^<(.*)>$")
    set(line "#include ${inc}\n")
    set(inc "${CMAKE_MATCH_1}")
  else()
    set(line "#include \"${inc}\"\n")
  endif()
  file(READ ${tree}/${file} original)
  file(APPEND ${tree}/${file} "${line}")
  run_check(rc out)
  file(WRITE ${tree}/${file} "${original}")
  string(FIND "${out}" "  ${file} includes \"${inc}\"" named)
  if(rc EQUAL 0 OR named EQUAL -1)
    message(FATAL_ERROR "${file} including \"${inc}\": the layers check did not refuse it:\n${out}")
  endif()
  math(EXPR count "${count} + 1")
endforeach()
run_check(rc out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the restored copy fails the layers check:\n${out}")
endif()
file(REMOVE_RECURSE ${tree})
message(STATUS "the layers check refused each of the ${count} planted includes")
