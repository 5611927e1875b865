// The base= and body= arguments of the Tail's methods (expose_body.cpp): a BasePose or a
// BaseMotion for the base, a Body and a BodyState for a floating body.
#pragma once

#include <pybind11/pybind11.h>

#include "usrt/base_motion.hpp"
#include "usrt/floating_body.hpp"
#include "usrt/simulator.hpp"

namespace usrt::py_mount {

namespace py = pybind11;

// The still base a static solve stands on (None: level): a BasePose, or a BaseMotion that is
// still; its gravity alone. ValueError for a base that moves.
BaseState still_base(const TailModel& model, const py::object& base);

// The Mount of a dynamic run: base a BaseMotion (or None), body a Body (or None) with
// body_state a BodyState (None: at rest at the origin, level). The objects it points to are
// the arguments', which outlive the run.
Mount mount(const py::object& base, const py::object& body, const py::object& body_state);

}  // namespace usrt::py_mount
