// usrt.Trajectory, SimulationOptions, SimulationResult and Tail.simulate /
// Tail.simulate_passive. A failed run raises usrt.SimulationError carrying the time
// reached, IDA's flag name and the partial result (marked partial).
#include <pybind11/stl.h>

#include "convert.hpp"
#include "py_tail.hpp"
#include "usrt/simulator.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

namespace {

struct PySimulation {
  SimulationResult r;
  int n_segments;
  bool partial;
};

MatrixX first_rows(const MatrixX& m, int rows) { return m.topRows(rows); }

py::object simulation_object(SimulationResult r, int n_segments, bool partial) {
  return py::cast(PySimulation{std::move(r), n_segments, partial});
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
      .def_property_readonly("t_begin", &Trajectory::t_begin)
      .def_property_readonly("t_end", &Trajectory::t_end)
      .def_property_readonly("kind", [](const Trajectory& t) {
        return t.kind() == Trajectory::Kind::joint_angles ? "joint_angles" : "cable_displacements";
      })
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
      .def_readonly("slack_tolerance", &SimulationOptions::slack_tolerance);

  py::class_<PySimulation>(m, "SimulationResult", R"doc(
Output of a dynamic run at the requested times: t (N,), q and v (N, nq), T and delta
(N, 3, n_segments; T = 0 on slack cables; T at the tie-off, motor_tensions at the motors), taut (per output, the taut cables of each
segment as in StaticResult.taut), events (switches), stats. partial is True on the result carried
by a SimulationError: only the rows reached are present.
)doc")
      .def_property_readonly("t", [](const PySimulation& s) { return cv::to_numpy(VectorX(s.r.t.head(s.r.outputs))); })
      .def_property_readonly("q", [](const PySimulation& s) { return cv::to_numpy(first_rows(s.r.q, s.r.outputs)); })
      .def_property_readonly("v", [](const PySimulation& s) { return cv::to_numpy(first_rows(s.r.v, s.r.outputs)); })
      .def_property_readonly("T", [](const PySimulation& s) {
        return cv::to_numpy_stack(first_rows(s.r.T, s.r.outputs), kCablesPerSegment, s.n_segments);
      })
      .def_property_readonly("motor_tensions", [](const PySimulation& s) {
        return cv::to_numpy_stack(first_rows(s.r.motor_T, s.r.outputs), kCablesPerSegment, s.n_segments);
      }, "(N, 3, n_segments) N: the tensions the motors pull, T through the holes' capstan friction at the "
         "cables' rates (T itself when mu_cable = 0)")
      .def_property_readonly("delta", [](const PySimulation& s) {
        return cv::to_numpy_stack(first_rows(s.r.delta, s.r.outputs), kCablesPerSegment, s.n_segments);
      })
      .def_property_readonly("taut", [](const PySimulation& s) {
        return cv::taut_rows(s.r.taut.topRows(s.r.outputs));
      })
      .def_property_readonly("events", [](const PySimulation& s) {
        py::list out;
        for (const SwitchEvent& e : s.r.events) {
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
        d["steps"] = s.r.stats.steps;
        d["residual_evals"] = s.r.stats.residual_evals;
        d["jacobian_evals"] = s.r.stats.jacobian_evals;
        d["nonlinear_iterations"] = s.r.stats.nonlinear_iterations;
        d["error_test_failures"] = s.r.stats.error_test_failures;
        d["nonlinear_failures"] = s.r.stats.nonlinear_failures;
        d["matrix_setups"] = s.r.stats.matrix_setups;
        d["events"] = s.r.events.size();
        return d;
      })
      .def_readonly("partial", &PySimulation::partial)
      .def("__len__", [](const PySimulation& s) { return s.r.outputs; });

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SimulationError& e) {
      const py::object cls = py::module_::import("usrt.errors").attr("SimulationError");
      const int S = static_cast<int>(e.partial.T.cols()) / kCablesPerSegment;
      const py::object exc = cls(e.what(), e.t, e.flag, simulation_object(e.partial, S, true));
      PyErr_SetObject(cls.ptr(), exc.ptr());
    }
  });

  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def(
      "simulate",
      [](PyTail& t, const Trajectory& traj, const py::handle& t_out, const py::object& q0, const py::object& v0,
         const py::object& options, const py::object& progress) {
        const TailModel& mdl = *t.model;
        const cv::CArray ta = cv::CArray::ensure(t_out);
        if (!ta || ta.ndim() != 1) throw py::value_error("t_out: expected a 1-D array of times");
        const VectorX times = cv::vector(t_out, "t_out", ta.shape(0));
        const bool has_q0 = !q0.is_none(), has_v0 = !v0.is_none();
        const VectorX vq0 = has_q0 ? cv::vector(q0, "q0", mdl.nq) : VectorX();
        const VectorX vv0 = has_v0 ? cv::vector(v0, "v0", mdl.nq) : VectorX();
        const SimulationOptions opt = options.is_none() ? SimulationOptions() : options.cast<SimulationOptions>();
        SimulationResult r;
        {
          py::gil_scoped_release release;
          Simulator sim(mdl, opt);
          if (!progress.is_none())
            sim.set_progress([&progress](int done, int total) {
              py::gil_scoped_acquire gil;
              progress(done, total);
            });
          r = sim.simulate(traj, times, has_q0 ? &vq0 : nullptr, has_v0 ? &vv0 : nullptr);
        }
        return simulation_object(std::move(r), mdl.n_segments, false);
      },
      py::arg("trajectory"), py::arg("t_out"), py::arg("q0") = py::none(), py::arg("v0") = py::none(),
      py::arg("options") = py::none(), py::arg("progress") = py::none(), R"doc(
Dynamic response to a prescribed Trajectory, output at t_out (within the trajectory).
Without q0 the run starts from the static solution at t_out[0] at rest (v0 = 0 unless
given). progress(done, total) is called after each output time. Raises SimulationError
(with .t, .flag, .partial) if IDA fails.
)doc");
  tail.def(
      "simulate_passive",
      [](PyTail& t, const py::handle& q0, const py::handle& v0, double t_end, const py::object& t_out,
         const py::object& options) {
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
        SimulationResult r;
        {
          py::gil_scoped_release release;
          Simulator sim(mdl, opt);
          r = sim.simulate_passive(vq0, vv0, run_times);
        }
        if (!starts_at_zero) {  // drop the start row the caller did not ask for
          const int k = r.outputs - 1;
          r.t = r.t.tail(k).eval();
          r.q = r.q.bottomRows(k).eval();
          r.v = r.v.bottomRows(k).eval();
          r.T = r.T.bottomRows(k).eval();
          r.delta = r.delta.bottomRows(k).eval();
          r.taut = r.taut.bottomRows(k).eval();
          r.outputs = k;
        }
        return simulation_object(std::move(r), mdl.n_segments, false);
      },
      py::arg("q0"), py::arg("v0"), py::arg("t_end"), py::arg("t_out") = py::none(), py::arg("options") = py::none(),
      "The tail without cables from (q0, v0) at t = 0, output at t_out (default 101 times up to t_end).");
}

}  // namespace usrt
