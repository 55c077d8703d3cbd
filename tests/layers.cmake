# The folders are layers: a file may include (with "..." or, naming a folder of this tree,
# <...>) only from its own layer and the layers below it:
#   public API < core/base (key tables, InputError, the world's stream keys)
#   < core/world (the world's models: communication, failures) < core/kernel, core/config
#   < core/runtime < core/optimum, core/campaign < results < app, python.
# bench sits on core (and the DQN's network, nn/, which plugins/dqn builds as a library for the
# tests and benchmarks). A plugin, and the out-of-tree example (examples/), sees the public API
# and its own folder only; python/ (the pybind11 module) the layers up to results/ and its own
# folder, never app/ or a plugin. LOCAL is a file of the includer's own folder (python/src/,
# plugins/dqn/ ...): found from the including file's folder or one above it, within that folder.
# Run as: cmake -DSRC=<tree> -P layers.cmake (tests/layers_check.cmake plants violations).
set(rules
  "include/seqalloc|seqalloc/"
  "core/base|seqalloc/ core/base/"
  "core/world|seqalloc/ core/base/ core/world/"
  "core/kernel|seqalloc/ core/base/ core/world/ core/kernel/"
  "core/config|seqalloc/ core/base/ core/world/ core/config/"
  "core/runtime|seqalloc/ core/base/ core/world/ core/kernel/ core/config/ core/runtime/"
  "core/optimum|seqalloc/ core/base/ core/world/ core/kernel/ core/config/ core/runtime/ core/optimum/"
  "core/campaign|seqalloc/ core/base/ core/world/ core/config/ core/campaign/"
  "results|seqalloc/ core/ results/"
  "app|seqalloc/ core/ results/ app/"
  "python|seqalloc/ core/ results/ LOCAL"
  "bench|seqalloc/ core/ nn/"
  "plugins|seqalloc/ LOCAL"
  "examples|seqalloc/ LOCAL")
set(bad "")
foreach(rule IN LISTS rules)
  string(REPLACE "|" ";" parts "${rule}")
  list(GET parts 0 dir)
  list(GET parts 1 allowed)
  string(REPLACE " " ";" allowed "${allowed}")
  file(GLOB_RECURSE files ${SRC}/${dir}/*.hpp ${SRC}/${dir}/*.cpp ${SRC}/${dir}/*.in)
  foreach(f IN LISTS files)
    # Quoted includes, and <...> ones that name a folder of this tree (a <core/...> would
    # otherwise slip past the rules wherever the tree's root is on the include path).
    file(STRINGS ${f} includes REGEX "^#include (\"|<(core|app|results|python|bench|plugins|examples)/)")
    # The includer's own folder: the first folder below ${dir} (python/src, plugins/dqn).
    file(RELATIVE_PATH rel ${SRC}/${dir} ${f})
    string(REGEX REPLACE "/.*" "" top "${rel}")
    set(own ${SRC}/${dir}/${top})
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^#include [\"<]([^\">]+)[\">].*" "\\1" inc "${line}")
      set(ok FALSE)
      foreach(prefix IN LISTS allowed)
        if(prefix STREQUAL "LOCAL")
          get_filename_component(at_dir ${f} DIRECTORY)
          while(NOT ok)
            string(FIND "${at_dir}/" "${own}/" within)
            if(EXISTS ${at_dir}/${inc} AND NOT inc MATCHES "\\.\\.")
              set(ok TRUE)
            elseif(at_dir STREQUAL own OR NOT within EQUAL 0)
              break()
            else()
              get_filename_component(at_dir ${at_dir} DIRECTORY)
            endif()
          endwhile()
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
