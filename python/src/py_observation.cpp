// seqalloc._core.Observation and Robot: what a policy may see at a decision (seqalloc/observation.hpp).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <tuple>

#include "py_bindings.hpp"
#include "py_observation.hpp"

namespace py = pybind11;

namespace seqalloc::py_module {

namespace {

const char* activity_name(Activity a) {
    switch (a) {
        case Activity::deciding:
            return "deciding";
        case Activity::moving:
            return "moving";
        case Activity::paused:
            return "paused";
        case Activity::working:
            return "working";
        case Activity::holding:
            return "holding";
        case Activity::finished:
            return "finished";
        case Activity::failed:
            return "failed";
    }
    return "?";
}

template <class T, class F>
py::array_t<T> column(std::size_t n, F&& f) {
    py::array_t<T> a(static_cast<py::ssize_t>(n));
    T* p = a.mutable_data();
    for (std::size_t i = 0; i < n; ++i) p[i] = f(i);
    return a;
}

// Value equality for the infos of two identical runs (PettingZoo's seed_test compares them).
auto robot_fields(const RobotView& r) {
    return std::tie(r.id, r.position, r.hop_target, r.action_target, r.task_segment, r.activity,
                    r.work_started, r.since);
}

bool same_robots(const std::vector<RobotView>& a, const std::vector<RobotView>& b) {
    return std::equal(
        a.begin(), a.end(), b.begin(), b.end(),
        [](const RobotView& x, const RobotView& y) { return robot_fields(x) == robot_fields(y); });
}

auto info_fields(const ScenarioInfo& i) {
    return std::tie(i.segments, i.reach, i.move_steps, i.robots, i.high_every, i.mu_low, i.mu_high,
                    i.mu_leak, i.p_leak, i.alpha);
}

bool same_observation(const pyobs::OwnedObservation& a, const pyobs::OwnedObservation& b) {
    const auto task = [](const TaskView& t) { return std::tie(t.status, t.holder, t.done_load); };
    return info_fields(a.info) == info_fields(b.info) &&
           std::tie(a.now, a.self, a.round_index, a.group, a.maintain, a.earlier) ==
               std::tie(b.now, b.self, b.round_index, b.group, b.maintain, b.earlier) &&
           same_robots(a.robots, b.robots) &&
           std::equal(a.tasks.begin(), a.tasks.end(), b.tasks.begin(), b.tasks.end(),
                      [&](const TaskView& x, const TaskView& y) { return task(x) == task(y); });
}

py::object robot_or_none(const RobotView* r) {
    return r ? py::cast(*r) : py::none();
}

void bind_robot(py::module_& m) {
    py::class_<RobotView>(m, "Robot", "A robot as the decider knows it (seqalloc::RobotView).")
        .def_readonly("id", &RobotView::id)
        .def_readonly("position", &RobotView::position)
        .def_readonly("hop_target", &RobotView::hop_target,
                      "committed segment (position + 1 mid-hop)")
        .def_readonly("action_target", &RobotView::action_target)
        .def_readonly("task_segment", &RobotView::task_segment, "-1 when it holds no task")
        .def_property_readonly("activity",
                               [](const RobotView& r) { return activity_name(r.activity); })
        .def_property_readonly("work_started", &RobotView::work_started_steps)
        .def_property_readonly("since", &RobotView::since_steps)
        .def(
            "__eq__",
            [](const RobotView& a, const RobotView& b) {
                return robot_fields(a) == robot_fields(b);
            },
            py::is_operator(), "every field equal (a value, as in infos; not hashable)")
        .def("__repr__", [](const RobotView& r) {
            return fmt::format(
                "Robot(id={}, position={}, hop_target={}, activity={}, task_segment={})", r.id,
                r.position, r.hop_target, activity_name(r.activity), r.task_segment);
        });
}

}  // namespace

void bind_observation(py::module_& m) {
    bind_robot(m);
    using O = pyobs::OwnedObservation;
    py::class_<O>(
        m, "Observation",
        "Everything a policy may see at a decision: robots, task status, priors; never the "
        "load of an unfinished task.")
        .def_property_readonly(
            "self", [](const O& o) { return o.self; }, "the decider's robot id")
        .def_property_readonly(
            "me", [](const O& o) { return o.robots.at(static_cast<std::size_t>(o.self)); })
        .def_property_readonly("position", [](const O& o) { return o.view().position(); })
        .def_property_readonly("reach", [](const O& o) { return o.info.reach; })
        .def_property_readonly("segments", [](const O& o) { return o.info.segments; })
        .def_property_readonly(
            "now", [](const O& o) { return to_steps(o.now); }, "time steps")
        .def_property_readonly("robots", [](const O& o) { return o.robots; })
        .def_property_readonly("round_index", [](const O& o) { return o.round_index; })
        .def_property_readonly("group", [](const O& o) { return o.group; })
        .def_property_readonly("maintain", [](const O& o) { return o.maintain; })
        .def_property_readonly(
            "earlier",
            [](const O& o) {
                std::vector<std::pair<int, bool>> out;
                for (const Action& a : o.earlier) out.emplace_back(a.forward, a.take_task);
                return out;
            },
            "actions already chosen in this round, as (forward, take_task)")
        .def_property_readonly(
            "task_status",
            [](const O& o) {
                return column<std::int8_t>(o.tasks.size(), [&](std::size_t i) {
                    return static_cast<std::int8_t>(o.tasks[i].status);
                });
            },
            "per segment 0..n_s: 0 free, 1 assigned, 2 done, 3 lost (robot failures; segment 0 "
            "holds no task)")
        .def_property_readonly("task_holder",
                               [](const O& o) {
                                   return column<std::int32_t>(o.tasks.size(), [&](std::size_t i) {
                                       return o.tasks[i].holder;
                                   });
                               })
        .def_property_readonly(
            "done_load",
            [](const O& o) {
                return column<float>(o.tasks.size(),
                                     [&](std::size_t i) { return o.tasks[i].done_load; });
            },
            "the realised load of each done task, 0 before it is done")
        .def_property_readonly("positions",
                               [](const O& o) {
                                   return column<std::int32_t>(o.robots.size(), [&](std::size_t i) {
                                       return o.robots[i].position;
                                   });
                               })
        .def_property_readonly("hop_targets",
                               [](const O& o) {
                                   return column<std::int32_t>(o.robots.size(), [&](std::size_t i) {
                                       return o.robots[i].hop_target;
                                   });
                               })
        .def(
            "status", [](const O& o, int s) { return static_cast<int>(o.view().status(s)); },
            py::arg("segment"))
        .def(
            "expected_load", [](const O& o, int s) { return o.view().expected_load(s); },
            py::arg("segment"))
        .def_property_readonly("last_in_reach", [](const O& o) { return o.view().last_in_reach(); })
        .def(
            "free_tasks_within_reach",
            [](const O& o) {
                std::vector<int> out;
                const Observation v = o.view();
                for (int s : v.free_tasks_within_reach()) out.push_back(s);
                return out;
            },
            "the free tasks from my own segment to last_in_reach, nearest first")
        .def(
            "gap_behind_at", [](const O& o, int x) { return o.view().gap_behind_at(x); },
            py::arg("x"))
        .def(
            "gap_after", [](const O& o, int f) { return o.view().gap_after(f); },
            py::arg("forward"))
        .def(
            "move_would_pause", [](const O& o, int f) { return o.view().move_would_pause(f); },
            py::arg("forward"))
        .def(
            "nearest_behind",
            [](const O& o, int n) {
                const Observation v = o.view();
                return robot_or_none(v.nearest_behind(n));
            },
            py::arg("n") = 1)
        .def(
            "nearest_ahead",
            [](const O& o, int n) {
                const Observation v = o.view();
                return robot_or_none(v.nearest_ahead(n));
            },
            py::arg("n") = 1)
        .def("__eq__", &same_observation, py::is_operator(),
             "every field equal: two identical runs give equal infos (not hashable)")
        .def("__repr__",
             [](const O& o) {
                 return fmt::format(
                     "Observation(self={}, position={}, now={}, robots={}, segments={})", o.self,
                     o.view().position(), to_steps(o.now), o.robots.size(), o.info.segments);
             })
        .def_static(
            "_from_capsule",
            [](py::capsule c) {
                const auto* obs = static_cast<const Observation*>(c.get_pointer());
                if (!obs || std::string(c.name() ? c.name() : "") != "seqalloc.Observation")
                    throw py::value_error("not a seqalloc.Observation capsule");
                return O::copy(*obs);
            },
            "A copy of the seqalloc::Observation a capsule points to (the python policy plugin).");
}

}  // namespace seqalloc::py_module
