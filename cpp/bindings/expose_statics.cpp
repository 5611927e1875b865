// Static solves on usrt.Tail (solve_static, solve_unloaded, static_trajectory), their
// result types and StaticOptions. The solver runs with
// the GIL released, under the tail's solver lock. The results and options pickle as
// tuples of their members after their layout's number (pickle_layout.hpp; multiprocessing, Dask).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "convert.hpp"
#include "pickle_layout.hpp"
#include "py_mount.hpp"
#include "py_tail.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;
namespace pl = pickle_layout;

namespace {

struct PyTrajectory {
  StaticTrajectory traj;
  int n_segments;
};

}  // namespace

void expose_statics(py::module_& m) {
  py::class_<StaticOptions>(m, "StaticOptions", "Newton settings of the static solver.")
      .def(py::init([](double tolerance, int max_iterations, double tension_tolerance, double max_step,
                       double slack_tolerance) {
             StaticOptions o{tolerance, max_iterations, tension_tolerance, max_step, slack_tolerance};
             o.validate();
             return o;
           }),
           py::arg("tolerance") = 1e-10, py::arg("max_iterations") = 50, py::arg("tension_tolerance") = 1e-9,
           py::arg("max_step") = 0.25, py::arg("slack_tolerance") = 1e-6)
      .def_readonly("tolerance", &StaticOptions::tolerance, "max |residual| (N m joint rows, m cable rows)")
      .def_readonly("max_iterations", &StaticOptions::max_iterations, "Newton iterations per pair choice")
      .def_readonly("tension_tolerance", &StaticOptions::tension_tolerance, "N; tensions >= -this count as >= 0")
      .def_readonly("max_step", &StaticOptions::max_step, "rad; largest angle change of one Newton step")
      .def_readonly("slack_tolerance", &StaticOptions::slack_tolerance,
                    "m; a slack cable may be this much longer than commanded")
      .def("__repr__",
           [](const StaticOptions& o) {
             return py::str("usrt.StaticOptions(tolerance={!r}, max_iterations={!r}, tension_tolerance={!r}, "
                            "max_step={!r}, slack_tolerance={!r})")
                 .format(o.tolerance, o.max_iterations, o.tension_tolerance, o.max_step, o.slack_tolerance)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const StaticOptions& o) {
            return pl::state<pl::kStaticOptions>(o.tolerance, o.max_iterations, o.tension_tolerance, o.max_step,
                                                 o.slack_tolerance);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kStaticOptions);
            StaticOptions o{t[0].cast<double>(), t[1].cast<int>(), t[2].cast<double>(), t[3].cast<double>(),
                            t[4].cast<double>()};
            o.validate();
            return o;
          }));

  py::class_<StaticResult>(m, "StaticResult", R"doc(
Answer of a static solve. q, T and delta are NaN unless converged: an unconverged
iterate is never returned as an answer; status, residual and message say what happened.
)doc")
      .def_property_readonly("q", [](const StaticResult& r) { return cv::to_numpy(r.q); }, "(nq,) rad")
      .def_property_readonly("T", [](const StaticResult& r) { return cv::to_numpy(r.T); },
                             "(3, n_segments) cable tensions at the tie-off, N; 0 for slack cables")
      .def_property_readonly("motor_tensions", [](const StaticResult& r) { return cv::to_numpy(r.motor_tensions); },
                             "(3, n_segments) the tensions the motors pull, N: T through the holes' capstan "
                             "friction at the commanded rates (T itself when mu_cable = 0)")
      .def_property_readonly("delta", [](const StaticResult& r) { return cv::to_numpy(r.delta); },
                             "(3, n_segments) geometric cable displacements at q, m")
      .def_property_readonly("taut", [](const StaticResult& r) { return cv::taut_tuple(r.taut); },
                             "the taut cables of each segment, e.g. ((2, 3), (1, 2)); (1,) one cable, () none; "
                             "() for the unloaded model")
      .def_property_readonly("stretch", [](const StaticResult& r) { return cv::to_numpy(r.stretch); },
                             "(3, n_segments) delta(q) - delta_des, m: 0 on taut cables, <= 0 on slack ones")
      .def_readonly("follower_stretch", &StaticResult::follower_stretch,
                    "m: largest delta(q) - delta_des of a pair's follower (its motor pays out to the shape)")
      .def_readonly("converged", &StaticResult::converged)
      .def_readonly("physical", &StaticResult::physical,
                    "converged with T >= 0 on the taut cables and the slack ones not stretched")
      .def_property_readonly("status", [](const StaticResult& r) { return std::string(to_string(r.status)); })
      .def_readonly("iterations", &StaticResult::iterations)
      .def_readonly("taut_choices", &StaticResult::taut_choices, "combinations of taut sets solved")
      .def_readonly("residual", &StaticResult::residual, "max |residual| at the answer (or the best failed attempt)")
      .def_readonly("message", &StaticResult::message)
      .def_property_readonly("body_wrench", [](const StaticResult& r) { return cv::to_numpy(VectorX(r.body_wrench)); },
                             "(6,) the tail's force (N) and moment (N m) on the base about o_1, base axes: its weight and "
                             "the weight's moment (docs/model.md section 8); NaN unless converged")
      .def("__repr__",
           [](const StaticResult& r) {
             return py::str("usrt.StaticResult(status='{}', physical={}, taut={}, q={}, T={}, iterations={}, "
                            "residual={:.3g})")
                 .format(to_string(r.status), r.physical, cv::taut_tuple(r.taut),
                         py::repr(cv::to_numpy(r.q).attr("round")(4).attr("tolist")()),
                         py::repr(cv::to_numpy(r.T).attr("round")(3).attr("tolist")()), r.iterations, r.residual)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const StaticResult& r) {
            return pl::state<pl::kStaticResult>(r.q, r.T, r.delta, r.stretch, r.follower_stretch, r.taut, r.converged,
                                                static_cast<int>(r.status), r.iterations, r.taut_choices, r.residual,
                                                r.message, r.physical, cv::to_numpy(VectorX(r.body_wrench)),
                                                r.motor_tensions);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kStaticResult);
            StaticResult r;
            r.q = t[0].cast<VectorX>(), r.T = t[1].cast<MatrixX>(), r.delta = t[2].cast<MatrixX>();
            r.stretch = t[3].cast<MatrixX>(), r.follower_stretch = t[4].cast<double>();
            r.taut = t[5].cast<TautSets>(), r.converged = t[6].cast<bool>();
            r.status = static_cast<StaticStatus>(t[7].cast<int>());
            r.iterations = t[8].cast<int>(), r.taut_choices = t[9].cast<int>(), r.residual = t[10].cast<double>();
            r.message = t[11].cast<std::string>(), r.physical = t[12].cast<bool>();
            r.body_wrench = t[13].cast<VectorX>();
            r.motor_tensions = t[14].cast<MatrixX>();
            return r;
          }));

  py::class_<PyTrajectory>(m, "StaticTrajectory", "Per-step answers of Tail.static_trajectory; NaN on failed steps.")
      .def_property_readonly("q", [](const PyTrajectory& r) { return cv::to_numpy(r.traj.q); }, "(steps, nq) rad")
      .def_property_readonly("T",
                             [](const PyTrajectory& r) {
                               return cv::to_numpy_stack(r.traj.T, kCablesPerSegment, r.n_segments);
                             },
                             "(steps, 3, n_segments) N, at the tie-off")
      .def_property_readonly("motor_tensions",
                             [](const PyTrajectory& r) {
                               return cv::to_numpy_stack(r.traj.motor_T, kCablesPerSegment, r.n_segments);
                             },
                             "(steps, 3, n_segments) N, at the motors (T when mu_cable = 0)")
      .def_property_readonly("taut", [](const PyTrajectory& r) { return cv::taut_rows(r.traj.taut); },
                             "per step, the taut cables of each segment as in StaticResult.taut (None on failed steps)")
      .def_property_readonly("taut_mask", [](const PyTrajectory& r) { return cv::taut_mask(r.traj.taut); },
                             "(steps, n_segments, 3) bool, True where cable j + 1 of segment k + 1 is taut (none on "
                             "failed steps): taut as an array (usrt.taut_sets)")
      .def_property_readonly("converged",
                             [](const PyTrajectory& r) {
                               py::array_t<bool> a(static_cast<py::ssize_t>(r.traj.status.size()));
                               for (std::size_t s = 0; s < r.traj.status.size(); ++s)
                                 a.mutable_data()[s] = r.traj.status[s] == StaticStatus::converged;
                               return a;
                             })
      .def_property_readonly("status",
                             [](const PyTrajectory& r) {
                               std::vector<std::string> s;
                               for (StaticStatus x : r.traj.status) s.emplace_back(to_string(x));
                               return s;
                             })
      .def_property_readonly("iterations",
                             [](const PyTrajectory& r) {
                               py::array_t<int> a(r.traj.iterations.size());
                               std::copy(r.traj.iterations.data(), r.traj.iterations.data() + r.traj.iterations.size(),
                                         a.mutable_data());
                               return a;
                             })
      .def_property_readonly("residual", [](const PyTrajectory& r) { return cv::to_numpy(r.traj.residual); })
      .def_property_readonly("body_wrench", [](const PyTrajectory& r) { return cv::to_numpy(r.traj.body_wrench); },
                             "(steps, 6) the tail's force (N) and moment (N m) on the base, as StaticResult.body_wrench")
      .def_property_readonly("failed_steps", [](const PyTrajectory& r) { return r.traj.failed_steps; })
      .def("__len__", [](const PyTrajectory& r) { return r.traj.q.rows(); })
      .def("__repr__",
           [](const PyTrajectory& r) {
             return py::str("usrt.StaticTrajectory(steps={}, n_segments={}, failed_steps={})")
                 .format(r.traj.q.rows(), r.n_segments, r.traj.failed_steps)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const PyTrajectory& r) {
            std::vector<int> status;
            for (StaticStatus x : r.traj.status) status.push_back(static_cast<int>(x));
            return pl::state<pl::kStaticTrajectory>(r.traj.q, r.traj.T, r.traj.taut, status, r.traj.iterations,
                                                    r.traj.residual, r.traj.failed_steps, r.n_segments,
                                                    r.traj.body_wrench, r.traj.motor_T);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kStaticTrajectory);
            PyTrajectory r{StaticTrajectory(), t[7].cast<int>()};
            r.traj.q = t[0].cast<MatrixX>(), r.traj.T = t[1].cast<MatrixX>();
            r.traj.taut = t[2].cast<Eigen::MatrixXi>();
            for (int x : t[3].cast<std::vector<int>>()) r.traj.status.push_back(static_cast<StaticStatus>(x));
            r.traj.iterations = t[4].cast<Eigen::VectorXi>(), r.traj.residual = t[5].cast<VectorX>();
            r.traj.failed_steps = t[6].cast<int>(), r.traj.body_wrench = t[8].cast<MatrixX>();
            r.traj.motor_T = t[9].cast<MatrixX>();
            return r;
          }));

  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def_property(
      "static_options", [](PyTail& t) { return t.solver.options(); },
      [](PyTail& t, const StaticOptions& o) {
        std::lock_guard<std::mutex> lock(t.solver_mutex);
        t.solver.set_options(o);
      });
  tail.def(
      "solve_static",
      [](PyTail& t, const py::handle& delta_des, const py::object& q0, const py::object& T0, const py::object& taut,
         const py::object& base, const py::object& delta_rate) {
        const TailModel& mdl = *t.model;
        const MatrixX d = cv::matrix(delta_des, "delta_des", kCablesPerSegment, mdl.n_segments);
        const BaseState ground = py_mount::still_base(mdl, base);
        const bool has_rate = !delta_rate.is_none();
        const MatrixX rate =
            has_rate ? cv::matrix(delta_rate, "delta_rate", kCablesPerSegment, mdl.n_segments) : MatrixX();
        const bool has_q0 = !q0.is_none(), has_T0 = !T0.is_none(), has_taut = !taut.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", mdl.nq) : VectorX();
        const MatrixX mT0 = has_T0 ? cv::matrix(T0, "T0", kCablesPerSegment, mdl.n_segments) : MatrixX();
        const std::vector<int> f = has_taut ? cv::taut_masks(taut, mdl.n_segments, "taut") : std::vector<int>();
        py::gil_scoped_release release;
        std::lock_guard<std::mutex> lock(t.solver_mutex);
        t.solver.set_base(ground);
        if (has_taut)
          return t.solver.solve_fixed(d, f, has_q0 ? &vq0 : nullptr, has_T0 ? &mT0 : nullptr, has_rate ? &rate : nullptr);
        return t.solver.solve(d, has_q0 ? &vq0 : nullptr, has_T0 ? &mT0 : nullptr, nullptr, has_rate ? &rate : nullptr);
      },
      py::arg("delta_des"), py::arg("q0") = py::none(), py::arg("T0") = py::none(), py::arg("taut") = py::none(),
      py::arg("base") = py::none(), py::arg("delta_rate") = py::none(), R"doc(
Static shape and tensions for prescribed cable displacements delta_des (3, n_segments), m.

Usually two cables of each segment are taut (T >= 0, delta(q) = delta_des) and the
third follows, paid out to the shape. Without taut, the choices are solved in the
search order (pairs first, then single cables, then none, summed over the segments): of
the all-pairs ones ahead of the first with a single cable, the physical one whose
followers are least stretched is returned; where no pair holds without a pushing cable,
a segment hangs on one cable or none, its slack cables not stretched
(delta(q) <= delta_des). With taut (one tuple of cable numbers per
segment, e.g. ((1, 2), (2, 3)); (3,), () or (1, 2, 3) too) only that choice is solved and
result.physical says whether it holds.
q0 (nq,) and T0 (3, n_segments) are the initial guess. base: a still, tilted base (a
BasePose or BaseMotion.still): statics sees its gravity direction; a base that moves is
refused (ValueError). delta_rate (3, n_segments), m/s: the commanded cable rates, which set
the direction of the cables' friction in their holes (mu_cable > 0; None: still cables,
whose tensions are the frictionless ones).
)doc");
  tail.def(
      "solve_unloaded",
      [](PyTail& t, const py::object& q0, const py::object& base) {
        const BaseState ground = py_mount::still_base(*t.model, base);
        const bool has_q0 = !q0.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", t.model->nq) : VectorX();
        py::gil_scoped_release release;
        std::lock_guard<std::mutex> lock(t.solver_mutex);
        t.solver.set_base(ground);
        return t.solver.solve_unloaded(has_q0 ? &vq0 : nullptr);
      },
      py::arg("q0") = py::none(), py::arg("base") = py::none(),
      "Equilibrium with all tensions zero: the 2n joint rows in q; base a still, tilted base as in solve_static.");
  tail.def(
      "static_trajectory",
      [](PyTail& t, const py::handle& seq, const py::object& q0, const py::object& T0, const py::object& taut,
         const py::object& base, const py::object& times, const py::object& rate_seq) {
        const TailModel& mdl = *t.model;
        const MatrixX d = cv::stack(seq, "delta_des_seq", kCablesPerSegment, mdl.n_segments);
        const BaseState ground = py_mount::still_base(mdl, base);
        if (!times.is_none() && !rate_seq.is_none()) throw py::value_error("t and delta_rate_seq: give one or neither");
        MatrixX rates;
        if (!rate_seq.is_none()) {
          rates = cv::stack(rate_seq, "delta_rate_seq", kCablesPerSegment, mdl.n_segments);
          if (rates.rows() != d.rows())
            throw py::value_error("delta_rate_seq: expected " + std::to_string(d.rows()) + " steps, got " +
                                  std::to_string(rates.rows()));
        } else if (!times.is_none()) {
          // the rates of the C2 interpolant of the displacements over t
          const VectorX tv = cv::vector(times, "t", d.rows());
          for (Eigen::Index s = 1; s < tv.size(); ++s)
            if (!(tv[s] > tv[s - 1])) throw py::value_error("t[" + std::to_string(s) + "] does not increase");
          rates = MatrixX::Zero(d.rows(), d.cols());
          if (d.rows() > 1) {
            const Trajectory spline = Trajectory::cable_displacements(tv, d);
            TailData scratch(mdl);
            CableTargets targets;
            for (Eigen::Index s = 0; s < tv.size(); ++s) {
              spline.cable_targets(mdl, scratch, tv[s], targets);
              rates.row(s) = Eigen::Map<const VectorX>(targets.rate.data(), d.cols()).transpose();
            }
          }
        }
        const bool has_rates = rates.size() > 0;
        const Eigen::Ref<const MatrixX> rates_ref(rates);
        const bool has_q0 = !q0.is_none(), has_T0 = !T0.is_none(), has_taut = !taut.is_none();
        if (has_T0 != has_taut) throw py::value_error("T0 and taut: give both or neither");
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", mdl.nq) : VectorX();
        const MatrixX mT0 = has_T0 ? cv::matrix(T0, "T0", kCablesPerSegment, mdl.n_segments) : MatrixX();
        const std::vector<int> taut0 = has_taut ? cv::taut_masks(taut, mdl.n_segments, "taut") : std::vector<int>();
        PyTrajectory out{StaticTrajectory(), mdl.n_segments};
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(t.solver_mutex);
          t.solver.set_base(ground);
          out.traj = t.solver.solve_trajectory(d, has_q0 ? &vq0 : nullptr, has_T0 ? &mT0 : nullptr,
                                               has_taut ? &taut0 : nullptr, has_rates ? &rates_ref : nullptr);
        }
        return out;
      },
      py::arg("delta_des_seq"), py::arg("q0") = py::none(), py::arg("T0") = py::none(), py::arg("taut") = py::none(),
      py::arg("base") = py::none(), py::arg("t") = py::none(), py::arg("delta_rate_seq") = py::none(), R"doc(
Static solves along delta_des_seq (steps, 3, n_segments), m. The first step searches the
taut sets; each later step starts from the previous converged one and changes the set
where a taut cable would push (it hands over to the slack one) or a slack one would
stretch. Failed steps are NaN with their status. q0, T0 and taut (the last step of an
earlier call) continue a trajectory without a new search. base: a still, tilted base, as
in solve_static. For the cables' friction (mu_cable > 0) each step needs the commanded
cable rates: with t (steps,), s, they are the time derivative of the C2 cubic interpolant of
delta_des_seq over t; delta_rate_seq (steps, 3, n_segments), m/s, gives them outright; with
neither the cables are still.
)doc");
}

}  // namespace usrt
