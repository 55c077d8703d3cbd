# The Python package `seqalloc` (docs/python.md): the C++ module seqalloc._core (pybind11) and the
# pure-Python files beside it, assembled in build/python/seqalloc so that
#   PYTHONPATH=build/python python3 -c "import seqalloc"
# works from the build tree; `cmake --install` puts it under lib/python3.X/dist-packages.
pybind11_add_module(seqalloc_python_core MODULE NO_EXTRAS src/module.cpp src/py_scenario.cpp
  src/py_observation.cpp src/py_engine.cpp)
set_target_properties(seqalloc_python_core PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/seqalloc)
target_link_libraries(seqalloc_python_core PRIVATE seqalloc_app)
target_include_directories(seqalloc_python_core PRIVATE ${PROJECT_SOURCE_DIR})
seqalloc_warnings(seqalloc_python_core)
add_dependencies(seqalloc_python_core seqalloc_greedy)

# The pure-Python files, copied at build time (an edit is picked up by the next build).
file(GLOB SEQALLOC_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/seqalloc/*.py)
set(_copied)
foreach(_f ${SEQALLOC_PY_FILES})
  get_filename_component(_n ${_f} NAME)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/seqalloc/${_n}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_f} ${CMAKE_BINARY_DIR}/python/seqalloc/${_n}
    DEPENDS ${_f})
  list(APPEND _copied ${CMAKE_BINARY_DIR}/python/seqalloc/${_n})
endforeach()
add_custom_target(seqalloc_python_package ALL DEPENDS ${_copied} seqalloc_python_core)


install(TARGETS seqalloc_python_core LIBRARY DESTINATION ${SEQALLOC_PYTHON_SITE}/seqalloc)
install(FILES ${SEQALLOC_PY_FILES} DESTINATION ${SEQALLOC_PYTHON_SITE}/seqalloc)
