# The `python` policy: a policy class written in Python, run by an embedded interpreter
# (docs/python.md). Built against the public plugin API and the Python embedding API only.
seqalloc_add_policy(python SOURCES python_policy.cpp LIBS pybind11::embed)
# The libpython the plugin links, made global when the plugin starts the interpreter; the two
# places of the seqalloc package it may put on sys.path, as absolute paths: the build's and the
# install prefix's (docs/plugins.md, "The python plugin's sys.path").
target_compile_definitions(seqalloc_python PRIVATE SEQALLOC_LIBPYTHON="${Python3_LIBRARIES}"
  SEQALLOC_BUILD_PLUGIN_DIR="${SEQALLOC_PLUGIN_OUTPUT_DIR}"
  SEQALLOC_BUILD_PYTHON_DIR="${CMAKE_BINARY_DIR}/python"
  SEQALLOC_INSTALL_PYTHON_DIR="${CMAKE_INSTALL_PREFIX}/${SEQALLOC_PYTHON_SITE}")
