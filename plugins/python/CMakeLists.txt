# The `python` policy: a policy class written in Python, run by an embedded interpreter
# (docs/python.md). Built against the public plugin API and the Python embedding API only.
seqalloc_add_policy(python SOURCES python_policy.cpp LIBS pybind11::embed)
# The libpython the plugin links, made global when the plugin starts the interpreter.
target_compile_definitions(seqalloc_python PRIVATE SEQALLOC_LIBPYTHON="${Python3_LIBRARIES}"
  SEQALLOC_PYTHON_SITE="${SEQALLOC_PYTHON_SITE}")
