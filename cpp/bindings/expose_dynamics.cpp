// usrt.Trajectory, SimulationOptions, SimulationResult and Tail.simulate /
// Tail.simulate_passive. A failed run raises usrt.SimulationError carrying the time
// reached, IDA's flag name and the partial result (marked partial). Trajectories, options
// and results pickle as tuples of their members after their layout's number
// (pickle_layout.hpp; multiprocessing, Dask).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "convert.hpp"
#include "pickle_layout.hpp"
#include "py_mount.hpp"
#include "py_tail.hpp"
#include "usrt/simulator.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;
namespace pl = pickle_layout;

namespace {

// A result as Python holds it: the engine's arrays moved into NumPy ones (no copy, each
// freed when the last reference to it goes), the rest as the engine gave it.
struct PySimulation {
  py::array_t<double> t, q, v, vdot, T, motor_T, delta, body_wrench;
  py::object body_position, body_orientation, body_velocity, body_angular_velocity;  // None on the fixed base
  Eigen::MatrixXi taut;  // outputs x n_segments masks
  std::vector<SwitchEvent> events;
  IntegratorStats stats;
  int outputs;
  int n_segments;
  bool partial;
};

// every per-output array without its first row
void drop_first_output(SimulationResult& r) {
  const int k = r.outputs - 1;
  auto drop = [](MatrixX& m) {
    if (m.rows() > 0) m = m.bottomRows(m.rows() - 1).eval();
  };
  r.t = r.t.tail(r.t.size() - 1).eval();
  for (MatrixX* m : {&r.q, &r.v, &r.vdot, &r.T, &r.motor_T, &r.delta, &r.body_wrench, &r.body_position,
                     &r.body_orientation, &r.body_velocity, &r.body_angular_velocity})
    drop(*m);
  r.taut = r.taut.bottomRows(r.taut.rows() - 1).eval();
  r.outputs = k;
}

py::object simulation_object(SimulationResult r, int n_segments, bool partial) {
  const int n = r.outputs;
  // a run that stopped early: only the rows it reached
  auto reached = [n](MatrixX& m) -> MatrixX&& {
    if (m.rows() > n) m.conservativeResize(n, Eigen::NoChange);
    return std::move(m);
  };
  auto posed = [&](MatrixX& m) -> py::object {
    if (m.rows() == 0) return py::none();
    return cv::take_numpy(reached(m));
  };
  PySimulation s;
  if (r.t.size() > n) r.t.conservativeResize(n);
  s.t = cv::take_numpy(std::move(r.t));
  s.q = cv::take_numpy(reached(r.q)), s.v = cv::take_numpy(reached(r.v)), s.vdot = cv::take_numpy(reached(r.vdot));
  s.T = cv::take_numpy_stack(reached(r.T), kCablesPerSegment, n_segments);
  s.motor_T = cv::take_numpy_stack(reached(r.motor_T), kCablesPerSegment, n_segments);
  s.delta = cv::take_numpy_stack(reached(r.delta), kCablesPerSegment, n_segments);
  s.body_wrench = cv::take_numpy(reached(r.body_wrench));
  s.body_position = posed(r.body_position), s.body_orientation = posed(r.body_orientation);
  s.body_velocity = posed(r.body_velocity), s.body_angular_velocity = posed(r.body_angular_velocity);
  s.taut = r.taut.topRows(std::min<Eigen::Index>(n, r.taut.rows()));
  s.events = std::move(r.events), s.stats = r.stats;
  s.outputs = n, s.n_segments = n_segments, s.partial = partial;
  return py::cast(std::move(s));
}

// an unpickled array, C-contiguous float64
py::array_t<double> state_array(const py::handle& a) {
  const cv::CArray c = cv::CArray::ensure(a);
  if (!c) throw py::value_error("SimulationResult: unpickled state holds a non-array");
  return c;
}

// a pose array, None on the fixed base
py::object state_posed(const py::handle& a) {
  if (a.is_none()) return py::none();
  return state_array(a);
}

const char* kind_name(const Trajectory& t) {
  return t.kind() == Trajectory::Kind::joint_angles ? "joint_angles" : "cable_displacements";
}

// the stats as a tuple, in IntegratorStats' order
py::tuple stats_tuple(const IntegratorStats& s) {
  return py::make_tuple(s.steps, s.residual_evals, s.jacobian_evals, s.nonlinear_iterations, s.error_test_failures,
                        s.nonlinear_failures, s.matrix_setups);
}

IntegratorStats stats_of(const py::tuple& t) {
  cv::check_state(t, 7, "SimulationResult.stats");
  IntegratorStats s;
  s.steps = t[0].cast<long>(), s.residual_evals = t[1].cast<long>(), s.jacobian_evals = t[2].cast<long>();
  s.nonlinear_iterations = t[3].cast<long>(), s.error_test_failures = t[4].cast<long>();
  s.nonlinear_failures = t[5].cast<long>(), s.matrix_setups = t[6].cast<long>();
  return s;
}

int array_ndim(const py::handle& a) {
  return py::isinstance<py::array>(a) ? static_cast<int>(a.cast<py::array>().ndim()) : -1;
}

// the events and the stats, as every layout holds them
void read_events_and_stats(PySimulation& s, const py::tuple& t) {
  for (const py::handle e : t[6].cast<py::list>()) {
    const py::tuple f = e.cast<py::tuple>();
    s.events.push_back({f[0].cast<double>(), f[1].cast<int>(), f[2].cast<int>(), f[3].cast<int>(),
                        f[4].cast<std::string>()});
  }
  s.stats = stats_of(t[7].cast<py::tuple>());
}

// the fields of layout 1 (and of the unnumbered 18 entries from 1f147c4 on)
PySimulation from_fields(const py::tuple& t) {
  PySimulation s;
  s.t = state_array(t[0]), s.q = state_array(t[1]), s.v = state_array(t[2]), s.T = state_array(t[3]);
  s.delta = state_array(t[4]), s.taut = t[5].cast<Eigen::MatrixXi>();
  read_events_and_stats(s, t);
  s.outputs = t[8].cast<int>(), s.n_segments = t[9].cast<int>(), s.partial = t[10].cast<bool>();
  s.body_wrench = state_array(t[11]), s.body_position = state_posed(t[12]);
  s.body_orientation = state_posed(t[13]), s.body_velocity = state_posed(t[14]);
  s.body_angular_velocity = state_posed(t[15]);
  s.motor_T = state_array(t[16]), s.vdot = state_array(t[17]);
  if (s.T.ndim() != 3 || s.delta.ndim() != 3 || s.motor_T.ndim() != 3)
    throw py::value_error("SimulationResult: the unpickled T, delta and motor_tensions are not all (N, 3, "
                          "n_segments) arrays (damaged)");
  return s;
}

// The unnumbered 18 entries of the builds from 32121ae to 1f147c4, which pickled the engine's
// matrices: each per-output one with the rows the engine allocated (the first `outputs`
// reached), T, delta and motor_T (rows, 3 n_segments) with column 3 segment + cable, a fixed
// base's pose arrays (0, 3) and (0, 4). What that build showed of them -- the first `outputs`
// rows, (N, 3, n_segments), None -- is what this one holds: converted value for value where
// every array has the shape that layout gave it, refused otherwise.
PySimulation from_engine_rows(const py::tuple& t) {
  const int n = t[8].cast<int>(), S = t[9].cast<int>();
  const std::string refused =
      "SimulationResult: the unpickled state has 18 entries, no layout number and a 2-D T (a build before 1f147c4), "
      "but ";
  if (n < 0 || S < 1)
    throw py::value_error(refused + "outputs " + std::to_string(n) + " and n_segments " + std::to_string(S));
  // the first n rows of a 2-D array of `cols` columns (any, when < 0) and at least n rows
  auto rows = [&](const py::handle& a, const char* field, Eigen::Index cols) -> MatrixX {
    if (array_ndim(a) != 2) throw py::value_error(refused + field + " is not a 2-D array");
    const MatrixX m = a.cast<MatrixX>();
    if (m.rows() < n || (cols >= 0 && m.cols() != cols))
      throw py::value_error(refused + field + " has shape " + cv::shape_of(a.cast<py::array>()) + ", not (>= " +
                            std::to_string(n) + ", " + (cols >= 0 ? std::to_string(cols) : std::string("nq")) + ")");
    return m.topRows(n);
  };
  auto posed = [&](const py::handle& a, const char* field, Eigen::Index cols) -> py::object {
    if (array_ndim(a) == 2 && a.cast<py::array>().shape(0) == 0 && a.cast<py::array>().shape(1) == cols)
      return py::none();
    return cv::take_numpy(rows(a, field, cols));
  };
  if (array_ndim(t[0]) != 1 || t[0].cast<py::array>().shape(0) < n)
    throw py::value_error(refused + "t is not a 1-D array of >= " + std::to_string(n) + " times");
  const Eigen::Index nc = kCablesPerSegment * S;
  PySimulation s;
  s.t = cv::take_numpy(VectorX(t[0].cast<VectorX>().head(n)));
  MatrixX q = rows(t[1], "q", -1);
  const Eigen::Index nq = q.cols();
  s.q = cv::take_numpy(std::move(q));
  s.v = cv::take_numpy(rows(t[2], "v", nq)), s.vdot = cv::take_numpy(rows(t[17], "vdot", nq));
  s.T = cv::take_numpy_stack(rows(t[3], "T", nc), kCablesPerSegment, S);
  s.delta = cv::take_numpy_stack(rows(t[4], "delta", nc), kCablesPerSegment, S);
  s.motor_T = cv::take_numpy_stack(rows(t[16], "motor_T", nc), kCablesPerSegment, S);
  const Eigen::MatrixXi taut = t[5].cast<Eigen::MatrixXi>();
  if (taut.rows() < n || taut.cols() != S)
    throw py::value_error(refused + "its taut masks are " + std::to_string(taut.rows()) + " x " +
                          std::to_string(taut.cols()) + ", not (>= " + std::to_string(n) + ") x " + std::to_string(S));
  s.taut = taut.topRows(n);
  read_events_and_stats(s, t);
  s.outputs = n, s.n_segments = S, s.partial = t[10].cast<bool>();
  s.body_wrench = cv::take_numpy(rows(t[11], "body_wrench", 6));
  s.body_position = posed(t[12], "body_position", 3), s.body_orientation = posed(t[13], "body_orientation", 4);
  s.body_velocity = posed(t[14], "body_velocity", 3);
  s.body_angular_velocity = posed(t[15], "body_angular_velocity", 3);
  return s;
}

}  // namespace

void expose_dynamics(py::module_& m) {
  py::class_<Trajectory>(m, "Trajectory", R"doc(
A prescribed motion: samples t (s, strictly increasing) of desired joint angles
q_des (steps, nq) rad -- mapped to cable displacements by the kinematic model -- or of
cable displacements delta_des (steps, 3, n_segments) m; interpolated by a C2
(not-a-knot cubic) spline with analytic derivatives.
)doc")
      .def(py::init([](const py::handle& t, const py::object& q_des, const py::object& delta_des) {
             if (q_des.is_none() == delta_des.is_none())
               throw py::value_error("Trajectory: give exactly one of q_des and delta_des");
             const cv::CArray ta = cv::CArray::ensure(t);
             if (!ta || ta.ndim() != 1) throw py::value_error("t: expected a 1-D array of times");
             const VectorX tv = cv::vector(t, "t", ta.shape(0));
             for (Eigen::Index i = 1; i < tv.size(); ++i)
               if (!(tv[i] > tv[i - 1]))
                 throw py::value_error("t[" + std::to_string(i) + "] = " + std::to_string(tv[i]) + " does not increase");
             if (!q_des.is_none()) {
               const cv::CArray qa = cv::CArray::ensure(q_des);
               if (!qa || qa.ndim() != 2) throw py::value_error("q_des: expected shape (steps, nq)");
               return Trajectory::joint_angles(tv, cv::matrix(q_des, "q_des", tv.size(), qa.shape(1)));
             }
             const cv::CArray da = cv::CArray::ensure(delta_des);
             if (!da || da.ndim() != 3 || da.shape(1) != 3 || da.shape(0) != tv.size())
               throw py::value_error("delta_des: expected shape (" + std::to_string(tv.size()) + ", 3, n_segments)");
             return Trajectory::cable_displacements(tv, cv::stack(delta_des, "delta_des", 3, da.shape(2)));
           }),
           py::arg("t"), py::arg("q_des") = py::none(), py::arg("delta_des") = py::none())
      .def("evaluate",
           [](const Trajectory& tr, const py::handle& t) {
             const cv::CArray ta = cv::CArray::ensure(t);
             if (!ta || ta.ndim() != 1) throw py::value_error("t: expected a 1-D array of times");
             const VectorX tv = cv::vector(t, "t", ta.shape(0));
             for (Eigen::Index s = 0; s < tv.size(); ++s)
               if (!(tv[s] >= tr.t_begin() && tv[s] <= tr.t_end()))
                 throw py::value_error("t[" + std::to_string(s) + "] = " + std::to_string(tv[s]) +
                                       " s: outside the trajectory's time range");
             MatrixX value(tv.size(), tr.channels()), d1(tv.size(), tr.channels()), d2(tv.size(), tr.channels());
             VectorX x(tr.channels()), dx(tr.channels()), ddx(tr.channels());
             for (Eigen::Index s = 0; s < tv.size(); ++s) {
               tr.evaluate(tv[s], x, dx, ddx);
               value.row(s) = x.transpose();
               d1.row(s) = dx.transpose();
               d2.row(s) = ddx.transpose();
             }
             return py::make_tuple(cv::to_numpy(value), cv::to_numpy(d1), cv::to_numpy(d2));
           },
           py::arg("t"),
           "The interpolant and its first two time derivatives at t: three (len(t), channels) arrays (q_des, its rate "
           "and acceleration; or delta_des, flattened [segment][cable], and its derivatives).")
      .def_property_readonly("t_begin", &Trajectory::t_begin)
      .def_property_readonly("t_end", &Trajectory::t_end)
      .def_property_readonly("kind", &kind_name)
      .def_property_readonly("t", [](const Trajectory& t) { return cv::to_numpy(t.sample_times()); },
                             "the sample times, s")
      .def_property_readonly("q_des",
                             [](const Trajectory& t) -> py::object {
                               if (t.kind() != Trajectory::Kind::joint_angles) return py::none();
                               return cv::to_numpy(t.samples());
                             },
                             "(steps, nq) rad, the samples of a joint-angle trajectory; None for the other kind")
      .def_property_readonly("delta_des",
                             [](const Trajectory& t) -> py::object {
                               if (t.kind() != Trajectory::Kind::cable_displacements) return py::none();
                               return cv::to_numpy_stack(t.samples(), 3, t.channels() / 3);
                             },
                             "(steps, 3, n_segments) m, the samples of a cable-displacement trajectory; None for "
                             "the other kind")
      .def("__repr__",
           [](const Trajectory& t) {
             return py::str("usrt.Trajectory(kind='{}', samples={}, t_begin={!r}, t_end={!r})")
                 .format(kind_name(t), t.sample_times().size(), t.t_begin(), t.t_end())
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const Trajectory& t) {
            return pl::state<pl::kTrajectory>(t.kind() == Trajectory::Kind::joint_angles, t.sample_times(),
                                              t.samples());
          },
          [](const py::tuple& state) {
            const py::tuple s = pl::fields(state, pl::kTrajectory);
            const VectorX times = s[1].cast<VectorX>();
            const MatrixX samples = s[2].cast<MatrixX>();
            return s[0].cast<bool>() ? Trajectory::joint_angles(times, samples)
                                     : Trajectory::cable_displacements(times, samples);
          }))
      .def("cable_rates",
           [](const Trajectory& tr, PyTail& tail, const py::handle& t) {
             const TailModel& mdl = *tail.model;
             const cv::CArray ta = cv::CArray::ensure(t);
             if (!ta || ta.ndim() != 1) throw py::value_error("t: expected a 1-D array of times");
             const VectorX tv = cv::vector(t, "t", ta.shape(0));
             const int nc = kCablesPerSegment * mdl.n_segments;
             if (tr.channels() != (tr.kind() == Trajectory::Kind::joint_angles ? mdl.nq : nc))
               throw py::value_error("trajectory: its channels do not match this tail");
             for (Eigen::Index s = 0; s < tv.size(); ++s)
               if (!(tv[s] >= tr.t_begin() && tv[s] <= tr.t_end()))
                 throw py::value_error("t[" + std::to_string(s) + "]: outside the trajectory's time range");
             MatrixX out(tv.size(), nc);
             CableTargets targets;
             for (Eigen::Index s = 0; s < tv.size(); ++s) {
               tr.cable_targets(mdl, tail.data, tv[s], targets);
               out.row(s) = Eigen::Map<const VectorX>(targets.rate.data(), nc).transpose();
             }
             return cv::to_numpy_stack(out, kCablesPerSegment, mdl.n_segments);
           },
           py::arg("tail"), py::arg("t"),
           "The commanded cable rates delta_des' (len(t), 3, n_segments), m/s, at times t: J q_des' of the "
           "joint angles' interpolant, or the displacements' own derivative.");

  py::class_<SimulationOptions>(m, "SimulationOptions", "IDA settings of the dynamic model.")
      .def(py::init([](double rtol, double atol, long max_steps, int max_events, double tension_tolerance,
                       double slack_tolerance) {
             SimulationOptions o{rtol, atol, max_steps, max_events, tension_tolerance, slack_tolerance};
             o.validate();
             return o;
           }),
           py::arg("rtol") = 1e-6, py::arg("atol") = 1e-8, py::arg("max_steps") = 500000,
           py::arg("max_events") = 10000, py::arg("tension_tolerance") = 1e-9, py::arg("slack_tolerance") = 1e-9)
      .def_readonly("rtol", &SimulationOptions::rtol)
      .def_readonly("atol", &SimulationOptions::atol)
      .def_readonly("max_steps", &SimulationOptions::max_steps, "IDA steps between two output times")
      .def_readonly("max_events", &SimulationOptions::max_events)
      .def_readonly("tension_tolerance", &SimulationOptions::tension_tolerance)
      .def_readonly("slack_tolerance", &SimulationOptions::slack_tolerance)
      .def("__repr__",
           [](const SimulationOptions& o) {
             return py::str("usrt.SimulationOptions(rtol={!r}, atol={!r}, max_steps={!r}, max_events={!r}, "
                            "tension_tolerance={!r}, slack_tolerance={!r})")
                 .format(o.rtol, o.atol, o.max_steps, o.max_events, o.tension_tolerance, o.slack_tolerance)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const SimulationOptions& o) {
            return pl::state<pl::kSimulationOptions>(o.rtol, o.atol, o.max_steps, o.max_events, o.tension_tolerance,
                                                     o.slack_tolerance);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kSimulationOptions);
            SimulationOptions o{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<long>(), t[3].cast<int>(),
                                t[4].cast<double>(), t[5].cast<double>()};
            o.validate();
            return o;
          }));

  py::class_<PySimulation>(m, "SimulationResult", R"doc(
Output of a dynamic run at the requested times: t (N,), q, v and vdot (N, nq), T, motor_tensions
and delta (N, 3, n_segments; T = 0 on slack cables; T at the tie-off, motor_tensions at the
motors), taut (per output, the taut cables of each segment as in StaticResult.taut),
body_wrench (N, 6: the tail's force and moment on the body, as Tail.body_wrench), events (switches), stats. On a moving base or a floating body,
body_position (N, 3), body_orientation (N, 4; w, x, y, z), body_velocity (N, 3) and
body_angular_velocity (N, 3) are its pose and twist (BodyState's conventions; None on the
fixed base). partial is True on the result carried by a SimulationError: only the rows
reached are present. The arrays are the engine's own buffers, handed over without a copy:
every access gives the same array (copy it to change it).
)doc")
      .def_readonly("t", &PySimulation::t)
      .def_readonly("q", &PySimulation::q)
      .def_readonly("v", &PySimulation::v)
      .def_readonly("vdot", &PySimulation::vdot, "(N, nq) rad/s^2, the joint accelerations")
      .def_readonly("body_wrench", &PySimulation::body_wrench, "(N, 6) [F_b; M_b], N and N m, about o_1 in base axes")
      .def_readonly("body_position", &PySimulation::body_position, "(N, 3) m, o_1 in the world; None on the fixed base")
      .def_readonly("body_orientation", &PySimulation::body_orientation,
                    "(N, 4) unit quaternions w, x, y, z of R_b; None on the fixed base")
      .def_readonly("body_velocity", &PySimulation::body_velocity, "(N, 3) m/s, of o_1, world axes; None on the fixed base")
      .def_readonly("body_angular_velocity", &PySimulation::body_angular_velocity,
                    "(N, 3) rad/s, base axes; None on the fixed base")
      .def_readonly("T", &PySimulation::T)
      .def_readonly("motor_tensions", &PySimulation::motor_T,
                    "(N, 3, n_segments) N: the tensions the motors pull, T through the holes' capstan friction at the "
                    "cables' rates (T itself when mu_cable = 0)")
      .def_readonly("delta", &PySimulation::delta)
      .def_property_readonly("taut", [](const PySimulation& s) { return cv::taut_rows(s.taut); })
      .def_property_readonly("taut_mask", [](const PySimulation& s) { return cv::taut_mask(s.taut); },
                             "(N, n_segments, 3) bool, True where cable j + 1 of segment k + 1 is taut: taut as "
                             "an array (usrt.taut_sets)")
      .def_property_readonly("events", [](const PySimulation& s) {
        py::list out;
        for (const SwitchEvent& e : s.events) {
          py::dict d;
          d["t"] = e.t;
          d["segment"] = e.segment + 1;
          d["from"] = cv::taut_tuple(e.from);
          d["to"] = cv::taut_tuple(e.to);
          d["reason"] = e.reason;
          out.append(d);
        }
        return out;
      }, "switches: dicts of t, segment (1-based), from, to (the segment's taut cables), reason")
      .def_property_readonly("stats", [](const PySimulation& s) {
        py::dict d;
        const py::tuple values = stats_tuple(s.stats);
        const char* names[] = {"steps", "residual_evals", "jacobian_evals", "nonlinear_iterations",
                               "error_test_failures", "nonlinear_failures", "matrix_setups"};
        for (std::size_t k = 0; k < values.size(); ++k) d[names[k]] = values[k];
        d["events"] = s.events.size();
        return d;
      })
      .def_readonly("partial", &PySimulation::partial)
      .def("__len__", [](const PySimulation& s) { return s.outputs; })
      .def("__repr__",
           [](const PySimulation& s) {
             auto time = [&s](int i) -> py::object {
               if (s.outputs == 0) return py::none();
               return py::float_(s.t[py::int_(i)].cast<double>());
             };
             return py::str("usrt.SimulationResult(outputs={}, t_begin={!r}, t_end={!r}, events={}, steps={}, "
                            "partial={})")
                 .format(s.outputs, time(0), time(s.outputs - 1),
                         s.events.size(), s.stats.steps, s.partial)
                 .cast<std::string>();
           })
      .def(py::pickle(
          [](const PySimulation& s) {
            py::list events;
            for (const SwitchEvent& e : s.events) events.append(py::make_tuple(e.t, e.segment, e.from, e.to, e.reason));
            return pl::state<pl::kSimulationResult>(s.t, s.q, s.v, s.T, s.delta, s.taut, events, stats_tuple(s.stats),
                                                    s.outputs, s.n_segments, s.partial, s.body_wrench, s.body_position,
                                                    s.body_orientation, s.body_velocity, s.body_angular_velocity,
                                                    s.motor_T, s.vdot);
          },
          [](const py::tuple& state) {
            const py::tuple t = pl::fields(state, pl::kSimulationResult);
            if (state.size() == t.size() && array_ndim(t[3]) == 2) return from_engine_rows(t);
            return from_fields(t);
          }));

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (SimulationError& e) {
      const py::object cls = py::module_::import("usrt.errors").attr("SimulationError");
      const int S = static_cast<int>(e.partial.T.cols()) / kCablesPerSegment;
      // (the partial result moved, not copied: it may be most of a long run)
      const py::object exc = cls(e.what(), e.t, e.flag, simulation_object(std::move(e.partial), S, true));
      PyErr_SetObject(cls.ptr(), exc.ptr());
    }
  });

  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def(
      "simulate",
      [](PyTail& t, const Trajectory& traj, const py::handle& t_out, const py::object& q0, const py::object& v0,
         const py::object& options, const py::object& progress, const py::object& base, const py::object& body,
         const py::object& body_state) {
        const TailModel& mdl = *t.model;
        const cv::CArray ta = cv::CArray::ensure(t_out);
        if (!ta || ta.ndim() != 1) throw py::value_error("t_out: expected a 1-D array of times");
        const VectorX times = cv::vector(t_out, "t_out", ta.shape(0));
        const bool has_q0 = !q0.is_none(), has_v0 = !v0.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", mdl.nq) : VectorX();
        const VectorX vv0 = has_v0 ? cv::vector(v0, "v0", mdl.nq) : VectorX();
        const SimulationOptions opt = options.is_none() ? SimulationOptions() : options.cast<SimulationOptions>();
        const Mount mount = py_mount::mount(base, body, body_state);
        SimulationResult r;
        {
          py::gil_scoped_release release;
          Simulator sim(mdl, opt);
          if (!progress.is_none())
            sim.set_progress([&progress](int done, int total) {
              py::gil_scoped_acquire gil;
              progress(done, total);
            });
          r = sim.simulate(traj, times, has_q0 ? &vq0 : nullptr, has_v0 ? &vv0 : nullptr, mount);
        }
        return simulation_object(std::move(r), mdl.n_segments, false);
      },
      py::arg("trajectory"), py::arg("t_out"), py::arg("q0") = py::none(), py::arg("v0") = py::none(),
      py::arg("options") = py::none(), py::arg("progress") = py::none(), py::arg("base") = py::none(),
      py::arg("body") = py::none(), py::arg("body_state") = py::none(), R"doc(
Dynamic response to a prescribed Trajectory, output at t_out (within the trajectory).
Without q0 the run starts from the static solution at t_out[0] at rest (v0 = 0 unless
given). progress(done, total) is called after each output time. Raises SimulationError
(with .t, .flag, .partial) if IDA fails.

The tail stands on the fixed, level base unless base (a BaseMotion covering t_out) moves it
as prescribed, or body (a Body) carries it in flight from body_state (a BodyState; default
level and at rest at the origin). The static start then sees gravity in the base's
orientation at t_out[0].
)doc");
  tail.def(
      "simulate_passive",
      [](PyTail& t, const py::handle& q0, const py::handle& v0, double t_end, const py::object& t_out,
         const py::object& options, const py::object& base, const py::object& body, const py::object& body_state) {
        const TailModel& mdl = *t.model;
        if (!(std::isfinite(t_end) && t_end > 0)) throw py::value_error("t_end: expected a time > 0");
        VectorX times;
        if (t_out.is_none()) {
          times = VectorX::LinSpaced(101, 0.0, t_end);
        } else {
          const cv::CArray ta = cv::CArray::ensure(t_out);
          if (!ta || ta.ndim() != 1) throw py::value_error("t_out: expected a 1-D array of times");
          times = cv::vector(t_out, "t_out", ta.shape(0));
          if (times.size() == 0 || times[0] < 0 || times[times.size() - 1] > t_end)
            throw py::value_error("t_out: times must lie within [0, t_end]");
        }
        const bool starts_at_zero = times.size() && times[0] == 0.0;
        VectorX run_times(times.size() + (starts_at_zero ? 0 : 1));
        if (starts_at_zero) {
          run_times = times;
        } else {
          run_times << 0.0, times;
        }
        const VectorX vq0 = cv::vector(q0, "q0", mdl.nq), vv0 = cv::vector(v0, "v0", mdl.nq);
        const SimulationOptions opt = options.is_none() ? SimulationOptions() : options.cast<SimulationOptions>();
        const Mount mount = py_mount::mount(base, body, body_state);
        SimulationResult r;
        {
          py::gil_scoped_release release;
          Simulator sim(mdl, opt);
          r = sim.simulate_passive(vq0, vv0, run_times, mount);
        }
        if (!starts_at_zero) drop_first_output(r);  // the start row the caller did not ask for
        return simulation_object(std::move(r), mdl.n_segments, false);
      },
      py::arg("q0"), py::arg("v0"), py::arg("t_end"), py::arg("t_out") = py::none(), py::arg("options") = py::none(),
      py::arg("base") = py::none(), py::arg("body") = py::none(), py::arg("body_state") = py::none(),
      "The tail without cables from (q0, v0) at t = 0, output at t_out (default 101 times up to t_end); base, body "
      "and body_state as in simulate.");
}

}  // namespace usrt
