// python/src/module.cpp — seqalloc._core: the kernel, the scenario keys, the batch of runs and the
// results table for Python. The Python package (python/seqalloc/) builds the user-facing API
// (Scenario.from_file, run, read_results, env.PipelineEnv) on these.
#include <dlfcn.h>
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <SQLiteCpp/Exception.h>
#include <atomic>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "core/config/scenario_io.hpp"
#include "core/kernel/lower_bounds.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "py_bindings.hpp"
#include "results/run_batch.hpp"
#include "results/wide_table.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace seqalloc::py_module {

namespace {

// The folder the seqalloc executable is in, or would be: the build tree's (this module in
// build/python/seqalloc/) or the install's (<prefix>/lib/python3.X/dist-packages/seqalloc/).
std::string home_of_this_module() {
    Dl_info info{};
    if (!dladdr(reinterpret_cast<void*>(&home_of_this_module), &info) || !info.dli_fname) return "";
    std::error_code ec;
    const fs::path dir = fs::weakly_canonical(info.dli_fname, ec).parent_path();
    const fs::path build = dir.parent_path().parent_path();
    if (fs::exists(build / "plugins", ec)) return build.string();
    const fs::path prefix = dir.parent_path().parent_path().parent_path().parent_path();
    return (prefix / "bin").string();
}

// seqalloc.run inside a run is refused (RuntimeError), not started: from a Python policy's
// calls (the python plugin marks its thread, plugins/python/python_policy.cpp), the run it
// belongs to waits for it; from another thread while one is under way too (one batch at a
// time, as in the CLI). The flag is set while a batch runs.
std::atomic<bool> batch_busy{false};

void refuse_reentry() {
    if (PyObject* dict = PyThreadState_GetDict()) {
        if (PyObject* what = PyDict_GetItemString(dict, "seqalloc.policy_call")) {  // borrowed
            throw std::runtime_error(
                "seqalloc.run: refused: called from the " + py::str(what).cast<std::string>() +
                " (a policy cannot start runs: the run that called it waits for it)");
        }
    }
    if (batch_busy.exchange(true))
        throw std::runtime_error(
            "seqalloc.run: refused: another seqalloc.run is under way in this process (one at a "
            "time; a policy, or another thread, cannot start one meanwhile)");
}

// What `seqalloc run --json` says of a batch that seqalloc.run reads.
py::dict batch_summary(const ScenarioDef& def, const RunBatch& batch) {
    const RunRecord& rec = batch.record();
    py::dict d;
    d["scenario"] = def.name;
    d["scenario_hash"] = rec.scenario_hash;
    d["policy"] = rec.policy;
    d["policy_config"] = rec.policy_config;
    d["seed"] = def.seed;
    d["robots"] = def.model.robots;
    d["campaign_id"] = batch.writer() ? batch.writer()->campaign_id() : 0;
    d["runs_skipped"] = batch.skipped();
    return d;
}

// The arguments of seqalloc.run, as the CLI's text where the CLI checks them (so the errors
// are `seqalloc run`'s own).
struct BatchArgs {
    std::string policy;
    std::vector<std::pair<std::string, std::string>> options;  // K=V, the keys distinct
    std::string runs, first_run, threads;
    BatchStore store;
};

// Runs the batch of `args` on `s` (results/run_batch.hpp), stored in args.store.db; returns
// batch_summary. Bad input raises ValueError with the CLI's one line; a database error
// RuntimeError.
py::dict run_batch(const PyScenario& s, const BatchArgs& args) {
    refuse_reentry();
    const std::unique_ptr<std::atomic<bool>, void (*)(std::atomic<bool>*)> busy(
        &batch_busy, [](std::atomic<bool>* b) { b->store(false); });
    std::optional<py::dict> summary;
    std::string error;
    bool input = true;
    {
        py::gil_scoped_release release;  // a Python policy plugin takes the GIL when it ranks
        try {
            const BatchRange range = parse_batch_range(args.runs, args.first_run, args.threads);
            PolicyConfig config;
            for (const auto& [key, value] : args.options) config.values[key] = value;
            const LoadedPolicy policy =
                load_policy(std::make_unique<PolicyLibrary>(PolicyLibrary::open(args.policy)),
                            std::move(config), s.def);
            RunBatch batch(s.def, policy.spec, range, args.store);
            if (batch.todo() > 0) batch.run();
            if (batch.todo() > 0 && batch.tally().completion.n == 0)
                std::cerr << fmt::format("seqalloc run: no run finished: {}\n",
                                         batch.tally().not_ok_text());
            const py::gil_scoped_acquire gil;
            summary = batch_summary(s.def, batch);
        } catch (const InputError& e) {
            error = e.what();
        } catch (const PluginError& e) {
            error = e.what();
        } catch (const PolicyError& e) {
            error = e.what();
        } catch (const SQLite::Exception& e) {
            error = fmt::format("database error: {}", e.what());
            input = false;
        } catch (const std::exception& e) {
            error = fmt::format("internal failure: {}", e.what());
            input = false;
        }
    }
    if (!error.empty()) {
        if (input) throw py::value_error(keys::escaped(error, 1 << 16));
        throw std::runtime_error(keys::escaped(error, 1 << 16));
    }
    return *summary;
}

py::object wide_value(const WideValue& v) {
    if (std::holds_alternative<std::int64_t>(v)) return py::int_(std::get<std::int64_t>(v));
    if (std::holds_alternative<double>(v)) return py::float_(std::get<double>(v));
    if (std::holds_alternative<std::string>(v)) return py::str(std::get<std::string>(v));
    return py::none();
}

// (columns, rows as tuples): the wide table of results/wide_table.hpp.
py::tuple read_wide(const std::string& db, const std::string& campaign, const std::string& where) {
    py::list cols, rows;
    WideQuery query{campaign, where, [] { return PyErr_CheckSignals() != 0; }};
    try {
        for_each_wide_row(
            db, query,
            [&](const WideColumns& c) {
                for (const auto& name : c) cols.append(name);
            },
            [&](const WideRow& row) {
                py::tuple t(row.size());
                for (std::size_t i = 0; i < row.size(); ++i) t[i] = wide_value(row[i]);
                rows.append(t);
            });
    } catch (const InputError& e) {
        if (PyErr_Occurred()) throw py::error_already_set();  // Ctrl-C: KeyboardInterrupt
        throw py::value_error(e.what());
    } catch (const SQLite::Exception& e) {
        throw std::runtime_error(fmt::format("database error: {}", e.what()));
    }
    return py::make_tuple(cols, rows);
}

py::dict bounds_of(const PyScenario& s) {
    const bool failures = s.def.failure.on();
    const LowerBounds b = lower_bounds(s.def.info(), s.def.failure_plan());  // off: no failure
    py::dict d;
    for_each_bound(b, [&](const char* name, auto value) { d[name] = value; });
    if (failures) d["failure"] = b.failure;  // docs/model.md, "A bound with failures"; nan, inf
    return d;
}

}  // namespace

}  // namespace seqalloc::py_module

PYBIND11_MODULE(_core, m) {
    using namespace seqalloc;
    using namespace seqalloc::py_module;
    m.doc() = "seqalloc's C++ core (use the seqalloc package, not this module directly)";
    PolicyLibrary::set_home(home_of_this_module());
    py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
    py::register_exception<PluginError>(m, "PluginError", PyExc_ValueError);
    bind_observation(m);
    bind_scenario(m);
    bind_engine(m);
    m.def(
        "bounds", &bounds_of, py::arg("scenario"),
        "The lower bounds of eqs. (2), (3), (13) and their parts, as `seqalloc bounds`; with robot "
        "failures also 'failure', the expected-value bound with failures.");
    m.def(
        "run_batch",
        [](const PyScenario& s, const std::string& policy,
           const std::vector<std::pair<std::string, std::string>>& options, const std::string& runs,
           const std::string& first_run, const std::string& threads, const std::string& db,
           const std::string& name, bool again, const std::string& provenance) {
            BatchArgs args{policy, options, runs, first_run, threads, {}};
            args.store = BatchStore{db, again, name, provenance, s.path};
            return run_batch(s, args);
        },
        py::arg("scenario"), py::arg("policy"), py::arg("options"), py::arg("runs"),
        py::arg("first_run"), py::arg("threads"), py::arg("db"), py::arg("name"), py::arg("again"),
        py::arg("provenance"),
        "`seqalloc run` in this process (results/run_batch.hpp): the runs stored in `db` under "
        "campaign `name`; returns what its --json summary says of them.");
    m.def("read_wide", &read_wide, py::arg("db"), py::arg("campaign") = "", py::arg("where") = "",
          "The wide results table: (columns, rows).");
    m.def("plugin_dirs", &PolicyLibrary::plugin_dirs,
          "The folders searched for policy plugins by name.");
}
