// python/src/py_bindings.hpp — the parts of seqalloc._core, one file each.
#pragma once
#include <pybind11/pybind11.h>

#include <string>
#include <utility>
#include <vector>

#include "core/config/scenario.hpp"

namespace seqalloc::py_module {

// A scenario as Python sees it: the definition, the file it came from and the keys set over it
// (so seqalloc.run hands the CLI the same arguments a user would type).
struct PyScenario {
    ScenarioDef def;
    std::string path;                                            // "" = the defaults (case 1)
    std::vector<std::pair<std::string, std::string>> overrides;  // (key, text), in order
};

void bind_observation(pybind11::module_& m);  // Observation, Robot (py_observation.cpp)
void bind_scenario(pybind11::module_& m);     // Scenario (py_scenario.cpp)
void bind_engine(pybind11::module_& m);       // Engine: a Stepper (py_engine.cpp)

}  // namespace seqalloc::py_module
