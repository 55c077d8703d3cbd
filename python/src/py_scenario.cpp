// seqalloc._core.Scenario: scenario files and keys with the CLI's parsing and checks.
#include <pybind11/stl.h>

#include "core/config/scenario_io.hpp"
#include "py_bindings.hpp"

namespace py = pybind11;

namespace seqalloc::py_module {

namespace {

PyScenario make(const std::string& path,
                const std::vector<std::pair<std::string, std::string>>& overrides) {
    PyScenario s;
    std::vector<std::string> given;  // the file's keys and the overrides: each must have an effect
    s.def = path.empty() ? default_scenario() : read_scenario_file(path, "path", &given);
    s.path = path;
    for (const auto& [key, text] : overrides) {
        const auto& known = scenario_keys();
        if (std::find(known.begin(), known.end(), key) == known.end())
            throw InputError(
                fmt::format("{}: not a scenario key (see seqalloc keys)", keys::escaped(key)));
        apply_scenario_key(s.def, key, text);
        s.overrides.emplace_back(key, text);
        given.push_back(key);
    }
    validate(s.def);
    refuse_ineffective(s.def, given);
    return s;
}

py::dict info_of(const ScenarioDef& def) {
    const ScenarioInfo i = def.info();
    py::dict d;
    d["segments"] = i.segments;
    d["reach"] = i.reach;
    d["move_steps"] = i.move_steps;
    d["robots"] = i.robots;
    d["high_every"] = i.high_every;
    d["mu_low"] = i.mu_low;
    d["mu_high"] = i.mu_high;
    d["mu_leak"] = i.mu_leak;
    d["p_leak"] = i.p_leak;
    d["alpha"] = i.alpha;
    return d;
}

}  // namespace

void bind_scenario(py::module_& m) {
    py::class_<PyScenario>(m, "Scenario")
        .def(py::init(&make), py::arg("path") = "",
             py::arg("overrides") = std::vector<std::pair<std::string, std::string>>{})
        .def_property_readonly("name", [](const PyScenario& s) { return s.def.name; })
        .def_property_readonly("seed", [](const PyScenario& s) { return s.def.seed; })
        .def_property_readonly("robots", [](const PyScenario& s) { return s.def.model.robots; })
        .def_property_readonly("segments", [](const PyScenario& s) { return s.def.model.segments; })
        .def_property_readonly("reach", [](const PyScenario& s) { return s.def.reach(); })
        .def_property_readonly("comm",
                               [](const PyScenario& s) {
                                   for (const auto& [k, v] : s.def.params())
                                       if (k == "comm") return v;
                                   return std::string("ideal");
                               })
        .def_property_readonly("hash", [](const PyScenario& s) { return s.def.hash(); })
        .def_property_readonly("path", [](const PyScenario& s) { return s.path; })
        .def_property_readonly("overrides", [](const PyScenario& s) { return s.overrides; })
        .def_property_readonly("info", [](const PyScenario& s) { return info_of(s.def); })
        .def(
            "params", [](const PyScenario& s) { return s.def.params(); },
            "Every key as (key, text), in the order of the key tables.");
    m.def("scenario_keys", &scenario_keys, "Every scenario key (seqalloc keys).");
}

}  // namespace seqalloc::py_module
