// usrt._core: the C++ engine, one expose_* file per engine topic.
#include <pybind11/pybind11.h>

#include "usrt/sundials_version.hpp"

namespace py = pybind11;

namespace usrt {
void expose_parameters(py::module_& m);
void expose_tail(py::module_& m);
void expose_body(py::module_& m);
void expose_statics(py::module_& m);
void expose_task(py::module_& m);
void expose_springs(py::module_& m);
void expose_dynamics(py::module_& m);
void expose_plant(py::module_& m);
void expose_friction(py::module_& m);
void expose_motor_loop(py::module_& m);
}  // namespace usrt

PYBIND11_MODULE(_core, m) {
  m.doc() = "USRT engine: kinematics, loads, mass matrix, the tail on a robot body, statics, inverse statics, spring design, dynamics, the elastic-cable plant, the simulated drives' motor loop.";
  usrt::expose_parameters(m);
  usrt::expose_tail(m);
  usrt::expose_body(m);
  usrt::expose_statics(m);
  usrt::expose_task(m);
  usrt::expose_springs(m);
  usrt::expose_dynamics(m);
  usrt::expose_plant(m);
  usrt::expose_friction(m);
  usrt::expose_motor_loop(m);
  m.attr("__version__") = USRT_VERSION;
  m.attr("sundials_version") = SUNDIALS_VERSION;  // the SUNDIALS the engine was built against
}
