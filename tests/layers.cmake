# The folders are layers: a file may include (with "...") only from its own layer and the
# layers below it. Public API < events < core/kernel, core/config < core/runtime < core/optimum,
# core/campaign < results < app; a plugin sees the public API and its own folder only.
set(rules
  "include/seqalloc|seqalloc/"
  "events|seqalloc/ events/"
  "core/kernel|seqalloc/ events/ core/kernel/"
  "core/config|seqalloc/ events/ core/config/"
  "core/runtime|seqalloc/ events/ core/kernel/ core/config/ core/runtime/"
  "core/optimum|seqalloc/ events/ core/kernel/ core/config/ core/runtime/ core/optimum/"
  "core/campaign|seqalloc/ events/ core/config/ core/campaign/"
  "results|seqalloc/ events/ core/ results/"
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
          if(NOT inc MATCHES "^(core|events|results|app)/")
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
