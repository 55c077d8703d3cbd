// plugins/python — a policy written in Python:
//
//   seqalloc run --policy python --policy-opt module=greedy --policy-opt class=Greedy
//                --policy-opt path=examples/python
//
// The class is made once per policy instance: cls() (or cls(args) with `args=TEXT`); per run
// its optional begin_run(context) gets {"seed": a 64-bit number from the run's own policy
// stream, "scenario": the priors}; at every decision rank(obs) gets a seqalloc.Observation (what
// a C++ policy sees, copied) and returns the actions best first: a list whose items are action
// indices (forward * 2 + take_task) or (forward, take_task) pairs. The engine applies the first
// valid one, as for any policy.
//
// The interpreter is started by the first python policy in a process that has none (the
// seqalloc executable) and kept until the process ends; inside Python (seqalloc.run) the
// running interpreter is used. Each call holds the GIL, so worker threads take turns. The
// seqalloc package is put on sys.path only from the build's or the install's own folder, and
// only when nobody else can write there (trusted_folder.hpp); a policy's calls cannot start
// another seqalloc.run (refused, RuntimeError).
#include <dlfcn.h>
#include <pybind11/embed.h>

#include <filesystem>
#include <mutex>
#include <seqalloc/policy.hpp>
#include <string>

#include "trusted_folder.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

// Starts the interpreter when the process has none; the GIL is then released so that any
// thread can take it.
void ensure_interpreter() {
    static std::once_flag once;
    std::call_once(once, [] {
        if (Py_IsInitialized()) return;
        // The host loaded this plugin with its symbols private: make libpython's global, so
        // that extension modules (seqalloc._core, numpy) find the interpreter they run in.
        if (!dlopen(SEQALLOC_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD))
            throw std::runtime_error(std::string("python policy: cannot share ") +
                                     SEQALLOC_LIBPYTHON + ": " + dlerror());
        Py_InitializeEx(0);  // no signal handlers: Ctrl-C stays the host's
        PyEval_SaveThread();
    });
}

// The folders of the seqalloc package this build knows, absolute (compile definitions): the
// build's python/ and the install prefix's dist-packages, the one of the layout this plugin is
// in first. Each is used only when it holds the package and nobody else can write it
// (trusted_folder.hpp); `refused` gets why the others were not.
std::vector<std::string> package_dirs(std::string& refused) {
    std::vector<std::string> candidates = {SEQALLOC_BUILD_PYTHON_DIR, SEQALLOC_INSTALL_PYTHON_DIR};
    Dl_info info{};
    std::error_code ec;
    if (dladdr(reinterpret_cast<void*>(&ensure_interpreter), &info) && info.dli_fname &&
        !fs::equivalent(fs::path(info.dli_fname).parent_path(), SEQALLOC_BUILD_PLUGIN_DIR, ec))
        std::swap(candidates[0], candidates[1]);
    std::vector<std::string> dirs;
    for (const std::string& d : candidates) {
        if (!fs::exists(fs::path(d) / "seqalloc" / "__init__.py", ec)) continue;
        const std::string why = seqalloc_python::untrusted_reason(d);
        if (why.empty())
            dirs.push_back(d);
        else
            refused += "; the seqalloc package in " + d + " is not used: " + why;
    }
    return dirs;
}

// The Python exception under way as one line: "TypeError: message".
std::string one_line(const py::error_already_set& e) {
    std::string s = e.what();
    const auto nl = s.find('\n');
    if (nl != std::string::npos) s.resize(nl);
    return s;
}

// Marks this thread as inside a call of a policy into Python while it lives, in the thread's
// state dict (key kPolicyCall): seqalloc._core refuses seqalloc.run there (a run inside the
// run that waits for the policy; python/src/module.cpp). Made and ended with the GIL held.
class PolicyCall {
public:
    static constexpr const char* kPolicyCall = "seqalloc.policy_call";
    explicit PolicyCall(const std::string& what) : dict_(PyThreadState_GetDict()) {
        if (!dict_) return;
        PyObject* old = PyDict_GetItemString(dict_, kPolicyCall);  // borrowed
        if (old) previous_ = py::reinterpret_borrow<py::object>(old);
        const py::str text(what);
        PyDict_SetItemString(dict_, kPolicyCall, text.ptr());
    }
    ~PolicyCall() {
        if (!dict_) return;
        if (previous_)
            PyDict_SetItemString(dict_, kPolicyCall, previous_.ptr());
        else if (PyDict_DelItemString(dict_, kPolicyCall) != 0)
            PyErr_Clear();
    }
    PolicyCall(const PolicyCall&) = delete;
    PolicyCall& operator=(const PolicyCall&) = delete;

private:
    PyObject* dict_;  // borrowed: the thread's own, alive while the GIL is held
    py::object previous_;
};

class PythonPolicy final : public seqalloc::Policy {
public:
    static constexpr seqalloc::Option kOptions[] = {
        {.name = "module",
         .type = seqalloc::OptionType::text,
         .help = "the Python module that holds the policy class (an import name)"},
        {.name = "class",
         .type = seqalloc::OptionType::text,
         .help = "the policy class: rank(obs) -> actions best first; optional begin_run(context)"},
        {.name = "path",
         .type = seqalloc::OptionType::text,
         .fallback = "",
         .help = "a folder put first on sys.path before the import (e.g. examples/python; "
                 "relative: to the current folder, in a campaign to the campaign file's)"},
        {.name = "args",
         .type = seqalloc::OptionType::text,
         .fallback = "",
         .help = "text given to the class when it is made: cls(args); empty: cls()"},
    };

    explicit PythonPolicy(const seqalloc::PolicyConfig& c)
        : module_(c.get("module")), class_(c.get("class")) {
        if (module_.empty() || class_.empty())
            throw std::invalid_argument(
                "python policy: give module=NAME and class=NAME (--policy-opt module=mypolicies "
                "--policy-opt class=Greedy)");
        ensure_interpreter();
        py::gil_scoped_acquire gil;
        // The members are Python objects: let go of them with the GIL held if making fails.
        try {
            const PolicyCall call("import and making of python policy " + module_ + "." + class_);
            make(c.get("path"), c.get("args"));
        } catch (const py::error_already_set& e) {
            instance_ = rank_ = begin_ = from_capsule_ = py::object();
            throw std::invalid_argument(fmt("", e));
        } catch (...) {
            instance_ = rank_ = begin_ = from_capsule_ = py::object();
            throw;
        }
    }
    ~PythonPolicy() override {
        if (!Py_IsInitialized()) {  // the host's interpreter has ended: nothing to give back
            for (py::object* o : {&instance_, &rank_, &begin_, &from_capsule_}) o->release();
            return;
        }
        py::gil_scoped_acquire gil;
        instance_ = rank_ = begin_ = from_capsule_ = py::object();
    }

    void begin_run(const seqalloc::RunContext& ctx) override {
        seqalloc::Rng rng = ctx.rng;
        const std::uint64_t seed = rng.next_u64();
        py::gil_scoped_acquire gil;
        if (!begin_) return;
        try {
            const PolicyCall call("begin_run() of python policy " + module_ + "." + class_);
            py::dict context;
            context["seed"] = seed;
            context["segments"] = ctx.scenario->segments;
            context["robots"] = ctx.scenario->robots;
            context["reach"] = ctx.scenario->reach;
            begin_(context);
        } catch (const py::error_already_set& e) {
            throw seqalloc::PolicyError(fmt("begin_run: ", e));
        }
    }

    void rank(const seqalloc::Observation& obs, seqalloc::ActionList& out) override {
        py::gil_scoped_acquire gil;
        py::object answer;
        try {
            const PolicyCall call("rank() of python policy " + module_ + "." + class_);
            py::capsule view(const_cast<seqalloc::Observation*>(&obs), "seqalloc.Observation");
            answer = rank_(from_capsule_(view));
        } catch (const py::error_already_set& e) {
            throw seqalloc::PolicyError(fmt("rank: ", e));
        }
        read_actions(answer, obs.reach(), out);
    }

private:
    std::string fmt(const char* where, const py::error_already_set& e) const {
        return "python policy " + module_ + "." + class_ + ": " + where + one_line(e);
    }

    void make(const std::string& path, const std::string& args) {
        const py::module_ sys = py::module_::import("sys");
        py::list sys_path = sys.attr("path");
        // Inside Python (seqalloc.run) the package is imported already: sys.path stays as is.
        std::string refused;
        if (!sys.attr("modules").contains("seqalloc"))
            for (const auto& d : package_dirs(refused))
                if (!sys_path.contains(d)) sys_path.insert(0, d);
        if (!path.empty()) {
            std::error_code ec;
            if (!fs::is_directory(path, ec))
                throw std::invalid_argument("python policy: path = " + path + ": no such folder");
            sys_path.insert(0, fs::absolute(path).string());
        }
        try {
            from_capsule_ =
                py::module_::import("seqalloc._core").attr("Observation").attr("_from_capsule");
        } catch (const py::error_already_set& e) {
            throw std::invalid_argument("python policy: cannot import seqalloc._core (" +
                                        one_line(e) + ")" + refused);
        }
        py::object cls = py::module_::import(module_.c_str()).attr(class_.c_str());
        instance_ = args.empty() ? cls() : cls(args);
        if (!py::hasattr(instance_, "rank"))
            throw std::invalid_argument("python policy " + module_ + "." + class_ +
                                        ": the class has no rank(obs) method");
        rank_ = instance_.attr("rank");
        if (py::hasattr(instance_, "begin_run")) begin_ = instance_.attr("begin_run");
    }

    // A list of actions: indices or (forward, take_task) pairs (any integer type: int, numpy's).
    void read_actions(const py::object& answer, int reach, seqalloc::ActionList& out) const {
        const auto bad = [&](const std::string& what) {
            return seqalloc::PolicyError(
                "python policy " + module_ + "." + class_ + ": rank returned " + what +
                "; expected a list of actions, each an index in [0, " +
                std::to_string(2 * reach + 1) +
                "] or a (forward, take_task) pair, forward in [0, " + std::to_string(reach) + "]");
        };
        if (!py::isinstance<py::list>(answer) && !py::isinstance<py::tuple>(answer))
            throw bad(py::str(py::type::of(answer).attr("__name__")).cast<std::string>());
        const auto integer = [](py::handle h) {
            return !py::isinstance<py::bool_>(h) && PyIndex_Check(h.ptr());
        };
        const auto whole = [&](py::handle h) {  // an integer object's value, any size
            const py::object v = py::reinterpret_steal<py::object>(PyNumber_Index(h.ptr()));
            if (!v) throw py::error_already_set();
            int overflow = 0;
            const long long x = PyLong_AsLongLongAndOverflow(v.ptr(), &overflow);
            if (overflow) throw bad(py::repr(h).cast<std::string>().substr(0, 40) + " (too large)");
            return x;
        };
        try {
            for (const py::handle item : answer) {
                if (integer(item)) {
                    const long long i = whole(item);
                    if (i < 0 || i > 2LL * reach + 1) throw bad("the index " + std::to_string(i));
                    out.push_back(seqalloc::Action::from_index(static_cast<int>(i)));
                    continue;
                }
                if ((py::isinstance<py::tuple>(item) || py::isinstance<py::list>(item)) &&
                    py::len(item) == 2 && integer(item[py::int_(0)])) {
                    const long long f = whole(item[py::int_(0)]);
                    if (f < 0 || f > reach) throw bad("forward = " + std::to_string(f));
                    out.push_back({static_cast<int>(f), py::bool_(item[py::int_(1)])});
                    continue;
                }
                throw bad(py::repr(item).cast<std::string>() + " in the list");
            }
        } catch (const py::error_already_set& e) {
            throw seqalloc::PolicyError(fmt("rank's answer: ", e));
        } catch (const py::cast_error& e) {
            throw bad(std::string("a number out of range (") + e.what() + ")");
        }
    }

    std::string module_, class_;
    py::object instance_, rank_, begin_, from_capsule_;
};

}  // namespace

SEQALLOC_POLICY_PLUGIN(PythonPolicy, "python", "1.0.0")
