// Spring design: the zero-actuation closed form and the batched simplified
// prescribed-configuration tensions that the optimisations in usrt.springs integrate.
#include <pybind11/stl.h>

#include "convert.hpp"
#include "py_tail.hpp"
#include "usrt/springs.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

void expose_springs(py::module_& m) {
  py::register_exception<std::domain_error>(m, "SingularBalanceError", PyExc_ValueError);
  m.def("zero_actuation", &zero_actuation_stiffness, py::arg("params"),
        "Extension-spring stiffnesses (n_links,), N/m, at which the unactuated tail rests straight.");
  m.def(
      "prescribed_tensions",
      [](const PyTail& t, const py::handle& configurations, std::pair<int, int> cables, const std::string& rows) {
        const TailModel& mdl = *t.model;
        const cv::CArray arr = cv::CArray::ensure(configurations);
        if (!arr || arr.ndim() != 2)
          throw py::value_error("configurations: expected shape (N, " + std::to_string(mdl.nq) + ")");
        const MatrixX Q = cv::matrix(configurations, "configurations", arr.shape(0), mdl.nq);
        TensionRows which;
        if (rows == "both")
          which = TensionRows::both;
        else if (rows == "pitch_shared")
          which = TensionRows::pitch_shared;
        else
          throw py::value_error("rows: expected 'both' or 'pitch_shared', got '" + rows + "'");
        const int a = cables.first - 1, b = cables.second - 1;
        PrescribedTensions out;
        {
          py::gil_scoped_release release;
          out = prescribed_tensions(mdl, Q, a, b, which);
        }
        if (which == TensionRows::pitch_shared) return py::tuple(py::make_tuple(cv::to_numpy(out.a), cv::to_numpy(out.b)));
        // columns 2(i-1) + X -> (N, n_links, 2): the same numbers, read row-major
        auto per_joint = [&](const MatrixX& c) {
          return cv::to_numpy(c).attr("reshape")(Q.rows(), mdl.n, 2);
        };
        return py::tuple(py::make_tuple(per_joint(out.a), per_joint(out.b)));
      },
      py::arg("tail"), py::arg("configurations"), py::arg("cables"), py::arg("rows") = "both",
      R"doc(
Tensions of the simplified prescribed-configuration model (docs/model.md section 6), affine in
each joint's own extension stiffness: T = a + b k_ex,i.

configurations (N, nq); cables (A, B), 1-based. rows='both': pitch and yaw rows of each
joint, returns a, b of shape (N, n_links, 2) ([..., 0] cable A, [..., 1] cable B);
rows='pitch_shared': pitch row only with T_A = T_B = T / 2, returns a, b (N, n_links)
of the subsegment tension T. Raises SingularBalanceError (a ValueError) naming the
configuration and joint where the two cables cannot balance the joint.
)doc");
}

}  // namespace usrt
