# The folders are layers: a file may include (with "...") only from its own layer and the
# layers below it. Public API < core/base (key tables, InputError, the world's stream keys)
# < world (the world's models: communication, failures) < core/kernel, core/config
# < core/runtime < core/optimum, core/campaign < results < app; a plugin sees the public API
# and its own folder only.
set(rules
  "include/seqalloc|seqalloc/"
  "core/base|seqalloc/ core/base/"
  "world|seqalloc/ core/base/ world/"
  "core/kernel|seqalloc/ core/base/ world/ core/kernel/"
  "core/config|seqalloc/ core/base/ world/ core/config/"
  "core/runtime|seqalloc/ core/base/ world/ core/kernel/ core/config/ core/runtime/"
  "core/optimum|seqalloc/ core/base/ world/ core/kernel/ core/config/ core/runtime/ core/optimum/"
  "core/campaign|seqalloc/ core/base/ world/ core/config/ core/campaign/"
  "results|seqalloc/ core/ world/ results/"
  "plugins|seqalloc/ LOCAL")
set(bad "")
foreach(rule IN LISTS rules)
  string(REPLACE "|" ";" parts "${rule}")
  list(GET parts 0 dir)
  list(GET parts 1 allowed)
  string(REPLACE " " ";" allowed "${allowed}")
  file(GLOB_RECURSE files ${SRC}/${dir}/*.hpp ${SRC}/${dir}/*.cpp ${SRC}/${dir}/*.in)
  foreach(f IN LISTS files)
    file(STRINGS ${f} includes REGEX "^#include \"")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${line}")
      set(ok FALSE)
      foreach(prefix IN LISTS allowed)
        if(prefix STREQUAL "LOCAL")
          if(NOT inc MATCHES "^(core|world|results|app|python|bench)/")
            set(ok TRUE)
          endif()
        else()
          string(FIND "${inc}" "${prefix}" at)
          if(at EQUAL 0)
            set(ok TRUE)
          endif()
        endif()
      endforeach()
      if(NOT ok)
        file(RELATIVE_PATH rel ${SRC} ${f})
        string(APPEND bad "  ${rel} includes \"${inc}\" (${dir} may include: ${allowed})\n")
      endif()
    endforeach()
  endforeach()
endforeach()
if(bad)
  message(FATAL_ERROR "includes against the layers:\n${bad}")
endif()
message(STATUS "every include follows the layers")
