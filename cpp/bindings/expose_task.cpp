// Task-space targets on usrt.Tail (solve_task, task_trajectory, the workspace samples), their
// result types and TaskOptions. The solver runs with the GIL released, under the tail's task lock.
// The results and options pickle as tuples of their members after their layout's number, as
// the static ones do (pickle_layout.hpp).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "convert.hpp"
#include "pickle_layout.hpp"
#include "py_mount.hpp"
#include "py_tail.hpp"
#include "usrt/workspace.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;
namespace pl = pickle_layout;

namespace {

struct PyTaskResult {
  TaskResult result;
  TaskKind kind;
  int n_segments;
};

struct PyTaskTrajectory {
  TaskTrajectory traj;
  TaskKind kind;
  int n_segments;
};

const char* kind_name(TaskKind k) { return k == TaskKind::tip ? "tip" : "directions"; }

// the achieved task quantity: tip (3,), directions (n_segments, 3)
py::array_t<double> achieved(const MatrixX& a, TaskKind kind) {
  if (kind == TaskKind::tip) return cv::to_numpy(VectorX(a.col(0)));
  return cv::to_numpy(MatrixX(a.transpose()));
}

// (3 n_segments) x m rows [segment][cable] as (3, n_segments, m)
py::array_t<double> cable_rows(const MatrixX& m, int n_segments) {
  py::array_t<double> a({3, n_segments, static_cast<int>(m.cols())});
  auto w = a.mutable_unchecked<3>();
  for (int k = 0; k < n_segments; ++k)
    for (int j = 0; j < 3; ++j)
      for (Eigen::Index c = 0; c < m.cols(); ++c) w(j, k, c) = m.rows() ? m(3 * k + j, c) : 0.0;
  return a;
}

// exactly one of tip and directions, as the engine's target
std::pair<TaskKind, MatrixX> target_of(const PyTail& t, const py::object& tip, const py::object& directions) {
  if (tip.is_none() == directions.is_none())
    throw py::value_error("give exactly one of tip (3,) and directions (n_segments, 3)");
  if (!tip.is_none()) return {TaskKind::tip, MatrixX(cv::vector(tip, "tip", 3))};
  return {TaskKind::directions, cv::matrix(directions, "directions", t.model->n_segments, 3).transpose()};
}

}  // namespace

void expose_task(py::module_& m) {
  py::class_<TaskOptions>(m, "TaskOptions", "Settings of the inverse-statics solver (docs/model.md section 9).")
      .def(py::init([](double tolerance, double optimality_tolerance, int max_iterations, double max_step,
                       double tension_tolerance, double stop_tolerance, double reach_tolerance, int max_working_sets) {
             TaskOptions o{tolerance,         optimality_tolerance, max_iterations,  max_step,
                           tension_tolerance, stop_tolerance,       reach_tolerance, max_working_sets};
             o.validate();
             return o;
           }),
           py::arg("tolerance") = 1e-10, py::arg("optimality_tolerance") = 1e-9, py::arg("max_iterations") = 50,
           py::arg("max_step") = 0.25, py::arg("tension_tolerance") = 1e-9, py::arg("stop_tolerance") = 1e-12,
           py::arg("reach_tolerance") = 1e-9, py::arg("max_working_sets") = 40)
      .def_readonly("tolerance", &TaskOptions::tolerance, "max |row|: N m joint rows, m tip rows, rad direction rows")
      .def_readonly("optimality_tolerance", &TaskOptions::optimality_tolerance,
                    "stationarity, relative to the objective's natural size")
      .def_readonly("max_iterations", &TaskOptions::max_iterations, "Newton iterations per working set")
      .def_readonly("max_step", &TaskOptions::max_step, "rad; largest angle change of one Newton step")
      .def_readonly("tension_tolerance", &TaskOptions::tension_tolerance, "N; tensions >= -this count as >= 0")
      .def_readonly("stop_tolerance", &TaskOptions::stop_tolerance, "rad; a bend up to beta_lim + this is within")
      .def_readonly("reach_tolerance", &TaskOptions::reach_tolerance,
                    "m or rad; a least-squares residual up to this is reachable")
      .def_readonly("max_working_sets", &TaskOptions::max_working_sets, "working sets tried per solve")
      .def("__repr__",
           [](const TaskOptions& o) {
             return py::str("usrt.TaskOptions(tolerance={!r}, optimality_tolerance={!r}, max_iterations={!r}, "
                            "max_step={!r}, tension_tolerance={!r}, stop_tolerance={!r}, reach_tolerance={!r}, "
                            "max_working_sets={!r})")
                 .format(o.tolerance, o.optimality_tolerance, o.max_iterations, o.max_step, o.tension_tolerance,
                         o.stop_tolerance, o.reach_tolerance, o.max_working_sets)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const TaskOptions& o) {
            return pl::state<pl::kTaskOptions>(o.tolerance, o.optimality_tolerance, o.max_iterations, o.max_step,
                                               o.tension_tolerance, o.stop_tolerance, o.reach_tolerance,
                                               o.max_working_sets);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kTaskOptions);
            TaskOptions o{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<int>(),    t[3].cast<double>(),
                          t[4].cast<double>(), t[5].cast<double>(), t[6].cast<double>(), t[7].cast<int>()};
            o.validate();
            return o;
          }));

  py::class_<PyTaskResult>(m, "TaskResult", R"doc(
Answer of Tail.solve_task. A reachable target is met exactly (to tolerance); one out of
reach gets the nearest reachable task quantity (reachable False, residual its distance:
m for a tip, rad for directions). q, T and delta are NaN unless converged: a failed solve
never returns its last iterate.
)doc")
      .def_property_readonly("kind", [](const PyTaskResult& r) { return kind_name(r.kind); }, "'tip' or 'directions'")
      .def_property_readonly("q", [](const PyTaskResult& r) { return cv::to_numpy(r.result.q); }, "(nq,) rad")
      .def_property_readonly("T", [](const PyTaskResult& r) { return cv::to_numpy(r.result.T); },
                             "(3, n_segments) cable tensions, N; 0 for slack cables")
      .def_property_readonly("delta", [](const PyTaskResult& r) { return cv::to_numpy(r.result.delta); },
                             "(3, n_segments) cable displacements of the shape, m: the followers paid out to it")
      .def_property_readonly("pairs", [](const PyTaskResult& r) { return cv::taut_tuple(r.result.taut); },
                             "the taut cables of each segment (its tensioned pair, or fewer), e.g. ((2, 3), (1, 2)); "
                             "taut is the same property, the name StaticResult uses")
      .def_property_readonly("stops",
                             [](const PyTaskResult& r) { return py::tuple(py::cast(r.result.stops)); },
                             "joints (1..n) held at their stop angle (beta = beta_lim)")
      .def_property_readonly("tip", [](const PyTaskResult& r) {
                               return r.kind == TaskKind::tip ? py::object(achieved(r.result.achieved, r.kind))
                                                              : py::object(py::none());
                             },
                             "(3,) m: the tip reached (tip targets)")
      .def_property_readonly("directions", [](const PyTaskResult& r) {
                               return r.kind == TaskKind::directions ? py::object(achieved(r.result.achieved, r.kind))
                                                                     : py::object(py::none());
                             },
                             "(n_segments, 3): the segment-end directions reached (direction targets)")
      .def_property_readonly("reachable", [](const PyTaskResult& r) { return r.result.reachable; })
      .def_property_readonly("converged", [](const PyTaskResult& r) { return r.result.converged; },
                             "an answer: the target, or the nearest reachable task quantity")
      .def_property_readonly("status", [](const PyTaskResult& r) { return std::string(to_string(r.result.status)); },
                             "converged, unreachable, or why the solve failed")
      .def_property_readonly("residual", [](const PyTaskResult& r) { return r.result.residual; },
                             "|tip - target| (m) or sqrt(sum of squared direction angles) (rad)")
      .def_property_readonly("effort", [](const PyTaskResult& r) { return r.result.effort; },
                             "sum of squared tensions, N^2")
      .def_property_readonly("iterations", [](const PyTaskResult& r) { return r.result.iterations; })
      .def_property_readonly("working_sets", [](const PyTaskResult& r) { return r.result.working_sets; },
                             "working sets (taut sets and stops) solved")
      .def_property_readonly("message", [](const PyTaskResult& r) { return r.result.message; })
      .def_property_readonly("dq_dtarget", [](const PyTaskResult& r) { return cv::to_numpy(r.result.dq_dtarget); },
                             "(nq, m) d q / d target: m = 3 (tip) or 3 n_segments (directions, segment by "
                             "segment; a direction's radial part changes nothing); empty unless converged")
      .def_property_readonly("ddelta_dtarget",
                             [](const PyTaskResult& r) { return cable_rows(r.result.ddelta_dtarget, r.n_segments); },
                             "(3, n_segments, m) d delta / d target")
      .def_property_readonly("dT_dtarget",
                             [](const PyTaskResult& r) { return cable_rows(r.result.dT_dtarget, r.n_segments); },
                             "(3, n_segments, m) d T / d target")
      .def("__repr__",
           [](const PyTaskResult& r) {
             return py::str("usrt.TaskResult({}, status='{}', reachable={}, residual={:.3g}, taut={})")
                 .format(kind_name(r.kind), to_string(r.result.status), r.result.reachable, r.result.residual,
                         cv::taut_tuple(r.result.taut))
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const PyTaskResult& p) {
            const TaskResult& r = p.result;
            return pl::state<pl::kTaskResult>(static_cast<int>(p.kind), p.n_segments, r.q, r.T, r.delta, r.achieved,
                                              r.taut, r.stops, r.converged, r.reachable, static_cast<int>(r.status),
                                              r.residual, r.effort, r.iterations, r.working_sets, r.dq_dtarget,
                                              r.ddelta_dtarget, r.dT_dtarget, r.message);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kTaskResult);
            PyTaskResult p{TaskResult(), static_cast<TaskKind>(t[0].cast<int>()), t[1].cast<int>()};
            TaskResult& r = p.result;
            r.q = t[2].cast<VectorX>(), r.T = t[3].cast<MatrixX>(), r.delta = t[4].cast<MatrixX>();
            r.achieved = t[5].cast<MatrixX>(), r.taut = t[6].cast<TautSets>(), r.stops = t[7].cast<std::vector<int>>();
            r.converged = t[8].cast<bool>(), r.reachable = t[9].cast<bool>();
            r.status = static_cast<TaskStatus>(t[10].cast<int>());
            r.residual = t[11].cast<double>(), r.effort = t[12].cast<double>();
            r.iterations = t[13].cast<int>(), r.working_sets = t[14].cast<int>();
            r.dq_dtarget = t[15].cast<MatrixX>(), r.ddelta_dtarget = t[16].cast<MatrixX>();
            r.dT_dtarget = t[17].cast<MatrixX>(), r.message = t[18].cast<std::string>();
            return p;
          }));

  py::class_<PyTaskTrajectory>(m, "TaskTrajectory", "Per-step answers of Tail.task_trajectory; NaN on failed steps.")
      .def_property_readonly("kind", [](const PyTaskTrajectory& r) { return kind_name(r.kind); })
      .def_property_readonly("q", [](const PyTaskTrajectory& r) { return cv::to_numpy(r.traj.q); }, "(steps, nq) rad")
      .def_property_readonly("T", [](const PyTaskTrajectory& r) { return cv::to_numpy_stack(r.traj.T, kCablesPerSegment, r.n_segments); },
                             "(steps, 3, n_segments) N")
      .def_property_readonly("delta", [](const PyTaskTrajectory& r) { return cv::to_numpy_stack(r.traj.delta, kCablesPerSegment, r.n_segments); },
                             "(steps, 3, n_segments) m, the followers paid out to the shape")
      .def_property_readonly("pairs", [](const PyTaskTrajectory& r) { return cv::taut_rows(r.traj.taut); },
                             "per step, the taut cables of each segment (None on failed steps); taut is the same "
                             "property, the name StaticTrajectory uses")
      .def_property_readonly("stops",
                             [](const PyTaskTrajectory& r) {
                               py::array_t<bool> a({static_cast<int>(r.traj.stops.rows()),
                                                    static_cast<int>(r.traj.stops.cols())});
                               auto w = a.mutable_unchecked<2>();
                               for (Eigen::Index s = 0; s < r.traj.stops.rows(); ++s)
                                 for (Eigen::Index i = 0; i < r.traj.stops.cols(); ++i) w(s, i) = r.traj.stops(s, i) != 0;
                               return a;
                             },
                             "(steps, n_links) bool: the joints held at their stop")
      .def_property_readonly("achieved",
                             [](const PyTaskTrajectory& r) {
                               if (r.kind == TaskKind::tip) return cv::to_numpy(r.traj.achieved);
                               py::array_t<double> a({static_cast<int>(r.traj.achieved.rows()), r.n_segments, 3});
                               auto w = a.mutable_unchecked<3>();
                               for (Eigen::Index s = 0; s < r.traj.achieved.rows(); ++s)
                                 for (int k = 0; k < r.n_segments; ++k)
                                   for (int x = 0; x < 3; ++x) w(s, k, x) = r.traj.achieved(s, 3 * k + x);
                               return a;
                             },
                             "the task quantity reached: (steps, 3) tips or (steps, n_segments, 3) directions")
      .def_property_readonly("converged",
                             [](const PyTaskTrajectory& r) {
                               py::array_t<bool> a(static_cast<py::ssize_t>(r.traj.status.size()));
                               for (std::size_t s = 0; s < r.traj.status.size(); ++s)
                                 a.mutable_data()[s] = r.traj.status[s] == TaskStatus::converged ||
                                                       r.traj.status[s] == TaskStatus::unreachable;
                               return a;
                             },
                             "(steps,) bool: an answer (the target or the nearest reachable one)")
      .def_property_readonly("reachable",
                             [](const PyTaskTrajectory& r) {
                               py::array_t<bool> a(static_cast<py::ssize_t>(r.traj.status.size()));
                               for (std::size_t s = 0; s < r.traj.status.size(); ++s)
                                 a.mutable_data()[s] = r.traj.status[s] == TaskStatus::converged;
                               return a;
                             })
      .def_property_readonly("status",
                             [](const PyTaskTrajectory& r) {
                               std::vector<std::string> s;
                               for (TaskStatus x : r.traj.status) s.emplace_back(to_string(x));
                               return s;
                             })
      .def_property_readonly("iterations",
                             [](const PyTaskTrajectory& r) {
                               py::array_t<int> a(r.traj.iterations.size());
                               std::copy(r.traj.iterations.data(), r.traj.iterations.data() + r.traj.iterations.size(),
                                         a.mutable_data());
                               return a;
                             })
      .def_property_readonly("residual", [](const PyTaskTrajectory& r) { return cv::to_numpy(r.traj.residual); },
                             "(steps,) m (tips) or rad (directions); NaN on failed steps")
      .def_property_readonly("failed_steps", [](const PyTaskTrajectory& r) { return r.traj.failed_steps; })
      .def_property_readonly("unreachable_steps", [](const PyTaskTrajectory& r) { return r.traj.unreachable_steps; })
      .def("__len__", [](const PyTaskTrajectory& r) { return r.traj.q.rows(); })
      .def("__repr__",
           [](const PyTaskTrajectory& r) {
             return py::str("usrt.TaskTrajectory({}, {} steps, {} failed, {} unreachable)")
                 .format(kind_name(r.kind), r.traj.q.rows(), r.traj.failed_steps, r.traj.unreachable_steps)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const PyTaskTrajectory& p) {
            const TaskTrajectory& r = p.traj;
            std::vector<int> status;
            for (TaskStatus x : r.status) status.push_back(static_cast<int>(x));
            return pl::state<pl::kTaskTrajectory>(static_cast<int>(p.kind), p.n_segments, r.q, r.T, r.delta,
                                                  r.achieved, r.taut, r.stops, status, r.iterations, r.residual,
                                                  r.failed_steps, r.unreachable_steps);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kTaskTrajectory);
            PyTaskTrajectory p{TaskTrajectory(), static_cast<TaskKind>(t[0].cast<int>()), t[1].cast<int>()};
            TaskTrajectory& r = p.traj;
            r.q = t[2].cast<MatrixX>(), r.T = t[3].cast<MatrixX>(), r.delta = t[4].cast<MatrixX>();
            r.achieved = t[5].cast<MatrixX>(), r.taut = t[6].cast<Eigen::MatrixXi>(), r.stops = t[7].cast<Eigen::MatrixXi>();
            for (int x : t[8].cast<std::vector<int>>()) r.status.push_back(static_cast<TaskStatus>(x));
            r.iterations = t[9].cast<Eigen::VectorXi>(), r.residual = t[10].cast<VectorX>();
            r.failed_steps = t[11].cast<int>(), r.unreachable_steps = t[12].cast<int>();
            return p;
          }));

  // taut: the pairs property itself under the statics' name
  for (const char* name : {"TaskResult", "TaskTrajectory"}) {
    py::object cls = m.attr(name);
    cls.attr("taut") = cls.attr("__dict__")["pairs"];
  }

  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def_property(
      "task_options", [](PyTail& t) { return t.task_solver.options(); },
      [](PyTail& t, const TaskOptions& o) {
        std::lock_guard<std::mutex> lock(t.task_mutex);
        t.task_solver.set_options(o);
      });
  tail.def(
      "solve_task",
      [](PyTail& t, const py::object& tip, const py::object& directions, const py::object& q0,
         const py::object& base) {
        const auto [kind, target] = target_of(t, tip, directions);
        const BaseState ground = py_mount::still_base(*t.model, base);
        const bool has_q0 = !q0.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", t.model->nq) : VectorX();
        PyTaskResult out{TaskResult(), kind, t.model->n_segments};
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(t.task_mutex);
          t.task_solver.set_base(ground);
          out.result = t.task_solver.solve(kind, target, has_q0 ? &vq0 : nullptr);
        }
        return out;
      },
      py::kw_only(), py::arg("tip") = py::none(), py::arg("directions") = py::none(), py::arg("q0") = py::none(),
      py::arg("base") = py::none(), R"doc(
Inverse statics (docs/model.md section 9): the static shape, tensions and cable
displacements whose task quantity meets the target -- tip (3,) m, the last disk's centre,
or directions (n_segments, 3), the axes z_k = R_end_k e_z of each segment's end disk (unit
vectors; normalised). Directions fix the shape; a tip leaves one degree of freedom, given to
the least sum of squared tensions of the taut cables. Every joint stays within its stop
(beta <= beta_lim): a target out of reach gets the nearest reachable task quantity, with
reachable False and residual its distance. q0 (nq,) starts from the static shape of its
cable displacements; without it the solve starts from the workspace samples nearest the
target and keeps the best answer. base: a still, tilted base (a BasePose or
BaseMotion.still), as in solve_static: the statics see its gravity direction, and the
targets are in its frame; a base that moves is refused.
)doc");
  tail.def(
      "task_trajectory",
      [](PyTail& t, const py::object& tips, const py::object& directions, const py::object& q0,
         const py::object& base) {
        if (tips.is_none() == directions.is_none())
          throw py::value_error("give exactly one of tips (steps, 3) and directions (steps, n_segments, 3)");
        const int S = t.model->n_segments;
        const TaskKind kind = tips.is_none() ? TaskKind::directions : TaskKind::tip;
        const MatrixX targets = kind == TaskKind::tip ? cv::steps(tips, "tips", {3})
                                                      : cv::steps(directions, "directions", {S, 3});
        const BaseState ground = py_mount::still_base(*t.model, base);
        const bool has_q0 = !q0.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", t.model->nq) : VectorX();
        PyTaskTrajectory out{TaskTrajectory(), kind, S};
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(t.task_mutex);
          t.task_solver.set_base(ground);
          out.traj = t.task_solver.solve_trajectory(kind, targets, has_q0 ? &vq0 : nullptr);
        }
        return out;
      },
      py::kw_only(), py::arg("tips") = py::none(), py::arg("directions") = py::none(), py::arg("q0") = py::none(),
      py::arg("base") = py::none(), R"doc(
solve_task along a path: tips (steps, 3) or directions (steps, n_segments, 3). Each step
starts from the last converged one (its taut cables and stops too), so the shape follows the
path continuously and the taut sets switch where the tensions ask; a step that does not
converge from there is solved again from its approach. Failed steps are NaN with their status.
base: a still, tilted base, as in solve_task.
)doc");
  tail.def(
      "workspace_samples",
      [](PyTail& t, int rays, int points_per_ray, const py::object& base) {
        const BaseState ground = py_mount::still_base(*t.model, base);
        std::vector<WorkspaceSample> w;
        {
          py::gil_scoped_release release;
          StaticSolver statics(*t.model);
          statics.set_base(ground);
          w = sample_workspace(*t.model, statics, rays, points_per_ray);
        }
        const int N = static_cast<int>(w.size()), nq = t.model->nq, S = t.model->n_segments;
        MatrixX tips(N, 3), q(N, nq), T(N, 3 * S), delta(N, 3 * S);
        Eigen::MatrixXi taut(N, S);
        py::array_t<int> stop(N), ray(N);
        for (int s = 0; s < N; ++s) {
          tips.row(s) = w[s].tip.transpose();
          q.row(s) = w[s].q.transpose();
          for (int k = 0; k < S; ++k) {
            taut(s, k) = w[s].taut[k];
            for (int j = 0; j < 3; ++j) {
              T(s, 3 * k + j) = w[s].T(j, k);
              delta(s, 3 * k + j) = w[s].delta(j, k);
            }
          }
          stop.mutable_data()[s] = w[s].stop;
          ray.mutable_data()[s] = w[s].ray;
        }
        py::dict out;
        out["tip"] = cv::to_numpy(tips);
        out["q"] = cv::to_numpy(q);
        out["T"] = cv::to_numpy_stack(T, kCablesPerSegment, S);
        out["delta"] = cv::to_numpy_stack(delta, kCablesPerSegment, S);
        out["taut"] = cv::taut_rows(taut);
        out["stop"] = stop;
        out["ray"] = ray;
        return out;
      },
      py::arg("rays"), py::arg("points_per_ray"), py::kw_only(), py::arg("base") = py::none(),
      R"doc(
Static shapes sampled over the cable displacements up to the stops (docs/model.md section 9):
the unloaded shape, then per ray (each segment commanded to bend alike along one direction,
scaled until a joint of the static shape reaches its stop) points_per_ray shapes, the last
with a joint at beta_lim. A dict of arrays: tip (N, 3) m, q (N, nq), T and delta (N, 3,
n_segments), taut (per sample), stop (N,) the joint at its stop (0: inside), ray (N,).
base: a still, tilted base (a BasePose or BaseMotion.still), as in solve_task: the statics
see its gravity direction and the tips are in its frame. Tail.workspace wraps it.
)doc");
}

}  // namespace usrt
