# seqalloc_add_policy(NAME SOURCES a.cpp ... [LIBS lib ...])
#
# Builds a policy plugin, seqalloc_<NAME>.so, against the public plugin API only
# (include/seqalloc). Works in the seqalloc tree and out of it:
#
#   include(/path/to/seqalloc/cmake/seqalloc_policy.cmake)
#   seqalloc_add_policy(mine SOURCES mine.cpp)
#
# then `seqalloc run --policy ./build/seqalloc_mine.so ...`.
get_filename_component(_seqalloc_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
if(EXISTS "${_seqalloc_root}/include/seqalloc/policy.hpp")
  set(SEQALLOC_API_INCLUDE_DIR "${_seqalloc_root}/include" CACHE INTERNAL "")
elseif(EXISTS "${_seqalloc_root}/../../include/seqalloc/policy.hpp")
  get_filename_component(SEQALLOC_API_INCLUDE_DIR "${_seqalloc_root}/../../include" ABSOLUTE CACHE INTERNAL "")
endif()

if(NOT TARGET seqalloc_api)
  add_library(seqalloc_api INTERFACE)
  target_include_directories(seqalloc_api INTERFACE ${SEQALLOC_API_INCLUDE_DIR})
  target_compile_features(seqalloc_api INTERFACE cxx_std_20)
endif()

function(seqalloc_add_policy name)
  cmake_parse_arguments(P "" "" "SOURCES;LIBS" ${ARGN})
  add_library(seqalloc_${name} MODULE ${P_SOURCES})
  target_link_libraries(seqalloc_${name} PRIVATE seqalloc_api ${P_LIBS})
  set_target_properties(seqalloc_${name} PROPERTIES PREFIX "" OUTPUT_NAME seqalloc_${name}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED SEQALLOC_PLUGIN_OUTPUT_DIR)
    set_target_properties(seqalloc_${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SEQALLOC_PLUGIN_OUTPUT_DIR})
  endif()
  if(COMMAND seqalloc_warnings)
    seqalloc_warnings(seqalloc_${name})
  else()
    target_compile_options(seqalloc_${name} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
endfunction()
