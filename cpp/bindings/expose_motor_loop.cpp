// usrt._core.MotorLoop, TorqueProfile and SyncWindow: the simulated drives' motor and
// position loop (firmware_sim.drive), the sampled load torque it evaluates without a call
// a substep, and how a drive judges the SYNC's period.
#include <functional>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "usrt/motor_loop.hpp"
#include "usrt/sync_window.hpp"
#include "usrt/torque_profile.hpp"

namespace usrt {

namespace py = pybind11;

void expose_motor_loop(py::module_& m) {
  py::class_<TorqueProfile>(m, "TorqueProfile", R"doc(
A load torque (N m) over module time from samples: linear between them, held outside.
t_offset is the module time of sample time 0 and may be set once a run starts.

TorqueProfile(t, torque, t_offset=0): t strictly increasing, as many torques, all finite.
)doc")
      .def(py::init<std::vector<double>, std::vector<double>, double>(), py::arg("t"), py::arg("torque"),
           py::arg("t_offset") = 0.0)
      .def("at", &TorqueProfile::at, py::arg("t"), "The torque at module time t.")
      .def_readwrite("t_offset", &TorqueProfile::offset, "s, the module time of sample time 0")
      .def_property_readonly("t", &TorqueProfile::times, "the sample times, s")
      .def_property_readonly("torque", &TorqueProfile::torques, "the samples, N m");

  py::class_<MotorLoop> loop(m, "MotorLoop", R"doc(
A simulated drive's motor and CSP position loop over the substeps between two calls
(SI, at the motor shaft): J w' = tau + tau_load(theta, w, t) - b w, tau = clamp(Kp (ref -
theta) + Kd (r - w) + tau_offset, +-tau_max), semi-implicit at h. ref runs from ref_from
at ref_rate over the segment's period, then holds at ref_to; r = feed_forward * ref_rate +
velocity_offset along it, velocity_offset after. In a quick stop the reference speed
ramps to 0 by quick_stop_decel * h a substep. Out of +-fe_window for longer than
fe_timeout, the run stops at that substep. Settings, state and inputs are its fields.
)doc");
  loop.def(py::init<>())
      .def(
          "run",
          [](MotorLoop& self, int steps, bool quick_stop, double now, const py::handle& load) {
            // the frequent cases first, each without a conversion of the others
            if (PyFloat_Check(load.ptr()) || PyLong_Check(load.ptr()))
              return self.run(steps, quick_stop, now, load.cast<double>());
            py::detail::make_caster<TorqueProfile> profile;  // one type look-up, not two
            if (profile.load(load, false))
              return self.run(steps, quick_stop, now, py::detail::cast_op<const TorqueProfile&>(profile));
            if (!PyCallable_Check(load.ptr()))
              throw py::type_error("MotorLoop.run: load must be a torque (N m), a TorqueProfile or a callable "
                                   "(theta, omega, t) -> N m, not " + std::string(py::str(load.get_type())));
            const py::object f = py::reinterpret_borrow<py::object>(load);
            return self.run(steps, quick_stop, now, std::function<double(double, double, double)>(
                                                        [&f](double theta, double omega, double t) {
                                                          return f(theta, omega, t).cast<double>();
                                                        }));
          },
          py::arg("steps"), py::arg("quick_stop"), py::arg("now"), py::arg("load"),
          "Run `steps` substeps from module time `now` under `load` (a torque, a TorqueProfile or a\n"
          "callable (theta, omega, t)); returns the bits FOLLOWING_ERROR and AT_REST.")
      .def("segment", &MotorLoop::segment, py::arg("target"), py::arg("tau_offset"), py::arg("velocity_offset"),
           "A new CSP segment, from ref_to to target (rad) over the period, with the cycle's offsets.")
      .def("position_counts", &MotorLoop::position_counts,
           "Position actual (0x6064): theta in counts, rounded half to even.")
      .def("torque_per_mille", &MotorLoop::torque_per_mille,
           "Torque actual (0x6077): tau per mille of rated_torque, rounded half to even, saturated to 16 bits.")
      .def_readonly_static("FOLLOWING_ERROR", &MotorLoop::kFollowingError)
      .def_readonly_static("AT_REST", &MotorLoop::kAtRest);
#define USRT_FIELD(name, doc) loop.def_readwrite(#name, &MotorLoop::name, doc)
  USRT_FIELD(inertia, "kg m^2, J");
  USRT_FIELD(viscous_friction, "N m s / rad, b");
  USRT_FIELD(kp, "N m / rad");
  USRT_FIELD(kd, "N m s / rad");
  USRT_FIELD(tau_max, "N m");
  USRT_FIELD(h, "s, a substep");
  USRT_FIELD(period, "s, the interpolation period");
  USRT_FIELD(feed_forward, "the velocity feed-forward, of the reference's rate");
  USRT_FIELD(fe_window, "rad, the following error window");
  USRT_FIELD(fe_timeout, "s");
  USRT_FIELD(quick_stop_decel, "rad/s^2");
  USRT_FIELD(rad_per_count, "rad, one encoder count");
  USRT_FIELD(rated_torque, "N m, what the torque actual is per mille of");
  USRT_FIELD(theta, "rad");
  USRT_FIELD(omega, "rad/s");
  USRT_FIELD(tau, "N m, the last substep's motor torque");
  USRT_FIELD(ref_from, "rad, the segment's start");
  USRT_FIELD(ref_to, "rad, the segment's end");
  USRT_FIELD(ref_rate, "rad/s, the reference's speed");
  USRT_FIELD(segment_t, "s into the segment");
  USRT_FIELD(fe_time, "s out of the following error window");
  USRT_FIELD(tau_offset, "N m");
  USRT_FIELD(velocity_offset, "rad/s");
#undef USRT_FIELD

  py::class_<SyncWindow>(m, "SyncWindow", R"doc(
How a simulated drive judges the SYNC against its interpolation period: over the last
SIZE intervals, each on time within TOLERANCE of the period or not. It locks on with most
of the window on time, or a full window whose median interval is the period; it lets go
only when none of it is on time and its mean interval is not the period either.
)doc")
      .def(py::init<>())
      .def("take", &SyncWindow::take, py::arg("interval"), py::arg("period"), py::arg("synchronised"),
           "One SYNC interval (s) against the period (s): synchronised after it, given whether it was.")
      .def("median", [](const SyncWindow& w) -> py::object {
             return w.size() ? py::float_(w.median()) : py::object(py::none());
           }, "s, the upper median of the intervals held; None without any")
      .def("clear", &SyncWindow::clear)
      .def_property_readonly("full", &SyncWindow::full)
      .def("__len__", &SyncWindow::size)
      .def_readonly_static("SIZE", &SyncWindow::kSize)
      .def_readonly_static("TOLERANCE", &SyncWindow::kTolerance);
}

}  // namespace usrt
