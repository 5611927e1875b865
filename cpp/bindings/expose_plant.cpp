// usrt.ElasticPlant: the tail behind elastic, unilateral cables (the plant of the
// closed-loop runs), stepped by the caller between motor cycles.
#include <memory>

#include <pybind11/stl.h>

#include "convert.hpp"
#include "py_tail.hpp"
#include "usrt/elastic_plant.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

namespace {
struct PyPlant {
  PyPlant(const PyTail& tail, PlantOptions options) : model(tail.model), plant(*model, options) {}
  std::shared_ptr<const TailModel> model;  // outlives the plant, which refers to it
  ElasticCablePlant plant;
  bool started = false;
};

PyPlant& started(PyPlant& p) {
  if (!p.started) throw py::value_error("ElasticPlant: call reset() first");
  return p;
}
}  // namespace

void expose_plant(py::module_& m) {
  py::class_<PyPlant>(m, "ElasticPlant", R"doc(
The tail behind elastic, unilateral cables: u, the length each motor has paid out (m),
against delta(q), the displacement the shape asks for. For an elongation e = delta(q) - u,
T = max(0, k f(e) + c f'(e) e'), with f the linear law e - b/2 past a toe e^2/2b that ends
at toe_tension (b = 2 toe_tension / k), and T = 0 for e <= 0; the tail obeys the joint
equations with those tensions, integrated by IDA. As the stiffness grows the cables
become the displacement constraints of the dynamic model. With the tail's mu_cable > 0, T
is the tie-off tension, the joints take the chord tensions of the routing holes' friction
and motor_tensions what the motors pull.

ElasticPlant(tail, stiffness=2e4 N/m, damping=50 N s/m, toe_tension=1 N, rtol=1e-6, atol=1e-8)
)doc")
      .def(py::init([](const PyTail& tail, double stiffness, double damping, double toe_tension, double rtol,
                       double atol) {
             PlantOptions o;
             o.stiffness = stiffness, o.damping = damping, o.toe_tension = toe_tension, o.rtol = rtol, o.atol = atol;
             return std::make_unique<PyPlant>(tail, o);
           }),
           py::arg("tail"), py::arg("stiffness") = PlantOptions{}.stiffness,
           py::arg("damping") = PlantOptions{}.damping, py::arg("toe_tension") = PlantOptions{}.toe_tension,
           py::arg("rtol") = 1e-6, py::arg("atol") = 1e-8)
      .def(
          "reset",
          [](PyPlant& p, double t0, const py::handle& q0, const py::object& v0, const py::object& u0) {
            const TailModel& mdl = *p.model;
            const VectorX q = cv::vector(q0, "q0", mdl.nq);
            const VectorX v = v0.is_none() ? VectorX::Zero(mdl.nq) : cv::vector(v0, "v0", mdl.nq);
            const MatrixX u = u0.is_none() ? MatrixX::Zero(kCablesPerSegment, mdl.n_segments)
                                           : cv::matrix(u0, "u0", kCablesPerSegment, mdl.n_segments);
            p.plant.reset(t0, q, v, u);
            p.started = true;
          },
          py::arg("t0"), py::arg("q0"), py::arg("v0") = py::none(), py::arg("u0") = py::none(),
          "Start at t0 from (q0, v0 = 0) with the motors' paid-out lengths u0 (3, n_segments) m, held.")
      .def(
          "advance",
          [](PyPlant& p, double t1, const py::handle& knots, const py::handle& u, const py::object& du) {
            started(p);
            const cv::CArray ka = cv::CArray::ensure(knots);
            if (!ka || ka.ndim() != 1) throw py::value_error("knots: expected a 1-D array of times");
            const VectorX k = cv::vector(knots, "knots", ka.shape(0));
            const MatrixX uu = cv::stack(u, "u", kCablesPerSegment, p.model->n_segments);
            if (uu.rows() != k.size())
              throw py::value_error("u: expected one (3, n_segments) entry per knot");
            const MatrixX dd = du.is_none() ? MatrixX() : cv::stack(du, "du", kCablesPerSegment, p.model->n_segments);
            if (dd.size() && dd.rows() != k.size())
              throw py::value_error("du: expected one (3, n_segments) entry per knot");
            py::gil_scoped_release release;
            p.plant.advance(t1, k, uu, dd);
          },
          py::arg("t1"), py::arg("knots"), py::arg("u"), py::arg("du") = py::none(),
          "Integrate to t1 with the paid-out lengths u (knots, 3, n_segments) m between the knots: cubic\n"
          "Hermite with the rates du (m/s, same shape), else linear. Raises SimulationError if IDA fails.")
      .def_property_readonly("t", [](PyPlant& p) { return started(p).plant.t(); })
      .def_property_readonly("q", [](PyPlant& p) { return cv::to_numpy(started(p).plant.q()); })
      .def_property_readonly("v", [](PyPlant& p) { return cv::to_numpy(started(p).plant.v()); })
      .def_property_readonly("T", [](PyPlant& p) { return cv::to_numpy(started(p).plant.tensions()); },
                             "(3, n_segments) N, the tie-off tensions")
      .def_property_readonly(
          "motor_tensions", [](PyPlant& p) { return cv::to_numpy(started(p).plant.motor_tensions()); },
          "(3, n_segments) N, what each motor pulls: T through the routing holes' friction at the cables' rates "
          "J(q) v (mu_cable > 0), T itself without friction")
      .def_property_readonly("elongations", [](PyPlant& p) { return cv::to_numpy(started(p).plant.elongations()); },
                             "(3, n_segments) m, delta(q) - u; negative: slack")
      .def_property_readonly("elastic_energy", [](PyPlant& p) { return started(p).plant.elastic_energy(); },
                             "J stored in the stretched cables")
      .def("__repr__",
           [](const PyPlant& p) {
             const PlantOptions& o = p.plant.options();
             return py::str("usrt.ElasticPlant(stiffness={!r}, damping={!r}, toe_tension={!r}, t={!r})")
                 .format(o.stiffness, o.damping, o.toe_tension,
                         p.started ? py::object(py::float_(p.plant.t())) : py::object(py::none()))
                 .cast<std::string>();
           })
      .def_property_readonly("stiffness", [](const PyPlant& p) { return p.plant.options().stiffness; })
      .def_property_readonly("damping", [](const PyPlant& p) { return p.plant.options().damping; })
      .def_property_readonly("toe_tension", [](const PyPlant& p) { return p.plant.options().toe_tension; })
      .def_property_readonly("stats", [](PyPlant& p) {
        const IntegratorStats& s = started(p).plant.stats();
        py::dict d;
        d["steps"] = s.steps;
        d["residual_evals"] = s.residual_evals;
        d["jacobian_evals"] = s.jacobian_evals;
        d["nonlinear_iterations"] = s.nonlinear_iterations;
        d["error_test_failures"] = s.error_test_failures;
        d["nonlinear_failures"] = s.nonlinear_failures;
        d["matrix_setups"] = s.matrix_setups;
        return d;
      });
}

}  // namespace usrt
