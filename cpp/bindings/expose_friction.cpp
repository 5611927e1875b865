// Cable friction on usrt.Tail (docs/model.md section 10): the wrap angles and the tensions along
// each cable, on request, for any shape, tie-off tensions and cable rates.
#include "convert.hpp"
#include "py_tail.hpp"
#include "usrt/cable_friction.hpp"
#include "usrt/forward.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

void expose_friction(py::module_& m) {
  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def(
      "cable_tensions",
      [](PyTail& t, const py::handle& q, const py::handle& T, const py::object& delta_rate) {
        const TailModel& mdl = *t.model;
        const VectorX vq = cv::vector(q, "q", mdl.nq);
        const MatrixX mT = cv::matrix(T, "T", kCablesPerSegment, mdl.n_segments);
        const MatrixX rate = delta_rate.is_none() ? MatrixX::Zero(kCablesPerSegment, mdl.n_segments)
                                                  : cv::matrix(delta_rate, "delta_rate", kCablesPerSegment,
                                                               mdl.n_segments);
        forward_position(mdl, t.data, vq);
        forward_cable_friction(mdl, t.data, rate);
        MatrixX chords(kCablesPerSegment * mdl.n_segments, mdl.n), motor(kCablesPerSegment, mdl.n_segments);
        chord_tensions(mdl, t.data, mT, chords);
        motor_tensions(mdl, t.data, mT, motor);
        MatrixX psi(mdl.n, kCablesPerSegment);
        for (int i = 0; i < mdl.n; ++i)
          for (int j = 0; j < kCablesPerSegment; ++j) psi(i, j) = t.data.friction.psi[i][j];
        py::dict out;
        out["chords"] = cv::to_numpy_stack(chords.transpose(), kCablesPerSegment, mdl.n_segments);
        out["motor"] = cv::to_numpy(motor);
        out["wrap_angles"] = cv::to_numpy(psi);
        out["sliding"] = cv::to_numpy(MatrixX(t.data.friction.sliding));
        return out;
      },
      py::arg("q"), py::arg("T"), py::arg("delta_rate") = py::none(), R"doc(
The tensions along the cables for tie-off tensions T (3, n_segments), N, at shape q and
cable rates delta_rate (3, n_segments), m/s (None: still cables), with this tail's
mu_cable. A dict: chords (n_links, 3, n_segments), the tension of each cable in subsegment
i (row i - 1; NaN beyond the cable's tie-off disk); motor (3, n_segments), the tension the
motor pulls; wrap_angles (n_links, 3), rad, the bend of cable j through the hole of disk i
(row i, disk 0 the module); sliding (3, n_segments), -tanh(delta_rate / v_eps).
Without friction every chord and every motor carries T.
)doc");
}

}  // namespace usrt
