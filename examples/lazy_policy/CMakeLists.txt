# An out-of-tree policy: three lines once seqalloc's helper is included.
#   cmake -S examples/lazy_policy -B /tmp/lazy -DSEQALLOC_DIR=/path/to/seqalloc && cmake --build /tmp/lazy
#   build/seqalloc run --scenario scenarios/case1.ini --policy /tmp/lazy/seqalloc_lazy.so
cmake_minimum_required(VERSION 3.20)
project(lazy_policy LANGUAGES CXX)
set(SEQALLOC_DIR "${CMAKE_CURRENT_LIST_DIR}/../.." CACHE PATH "seqalloc source tree or install prefix/lib/cmake/seqalloc")
include(${SEQALLOC_DIR}/cmake/seqalloc_policy.cmake)
seqalloc_add_policy(lazy SOURCES lazy.cpp)
