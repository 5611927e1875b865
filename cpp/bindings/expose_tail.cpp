// usrt.Tail: kinematics, loads, joint equations and the mass matrix.
#include <pybind11/stl.h>

#include "convert.hpp"
#include "py_tail.hpp"
#include "usrt/base_motion.hpp"
#include "usrt/cables.hpp"
#include "usrt/damping.hpp"
#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/inertia.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

py::object read_only_parameters(const Parameters& p);  // expose_parameters.cpp

namespace {

VectorX configuration(const PyTail& t, const py::handle& q, const char* name = "q") {
  return cv::vector(q, name, t.model->nq);
}
MatrixX tensions(const PyTail& t, const py::handle& T) {
  return cv::matrix(T, "T", kCablesPerSegment, t.model->n_segments);
}
// cable rates (3 x n_segments), empty for None
MatrixX rates(const PyTail& t, const py::object& delta_rate) {
  return delta_rate.is_none() ? MatrixX() : cv::matrix(delta_rate, "delta_rate", kCablesPerSegment, t.model->n_segments);
}
// kinematics and the local subsegment pass, at q
void at(PyTail& t, const VectorX& q, bool with_derivatives = false) {
  forward_position(*t.model, t.data, q, with_derivatives);
}

py::dict kinematics_dict(PyTail& t, const VectorX& q) {
  const TailModel& m = *t.model;
  at(t, q);
  const int n = m.n;
  MatrixX joints(n, 3), coms(n, 3), disks(n + 1, 3), rho(n, 3), gam(n, 3), a(n, 3), b(n, 3);
  py::array_t<double> holes({n + 1, kCablesPerSegment, 3});
  py::array_t<double> rotations({n + 1, 3, 3});
  auto h = holes.mutable_unchecked<3>();
  auto R = rotations.mutable_unchecked<3>();
  for (int i = 0; i <= n; ++i) {
    disks.row(i) = t.data.d[i].transpose();
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const Eigen::Vector3d p = hole_position(m, t.data, i, j);
      for (int x = 0; x < 3; ++x) h(i, j, x) = p[x];
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(i, r, c) = t.data.R[i](r, c);
    if (i == 0) continue;
    joints.row(i - 1) = t.data.o[i].transpose();
    coms.row(i - 1) = t.data.c[i].transpose();
    rho.row(i - 1) = t.data.rho[i].transpose();
    gam.row(i - 1) = t.data.gam[i].transpose();
    a.row(i - 1) = spring_anchor_lower(m, t.data, i).transpose();
    b.row(i - 1) = spring_anchor_upper(m, t.data, i).transpose();
  }
  py::dict out;
  out["joints"] = cv::to_numpy(joints);
  out["disks"] = cv::to_numpy(disks);
  out["coms"] = cv::to_numpy(coms);
  out["holes"] = holes;
  out["rotations"] = rotations;
  out["pitch_axes"] = cv::to_numpy(rho);
  out["yaw_axes"] = cv::to_numpy(gam);
  out["spring_lower"] = cv::to_numpy(a);
  out["spring_upper"] = cv::to_numpy(b);
  return out;
}

}  // namespace

void expose_tail(py::module_& m) {
  py::class_<PyTail>(m, "Tail", R"doc(
A USRT built from Parameters. q is (phi_1..phi_n, theta_1..theta_n), rad; cable
quantities are [cable j, segment k] arrays of shape (3, n_segments); Jacobian rows are
ordered cable 1..3 of segment 1, then segment 2 (delta.T.ravel() order).
)doc")
      .def(py::init([](const Parameters& p) { return std::make_unique<PyTail>(p); }), py::arg("params") = Parameters())
      .def_property_readonly("params", [](const PyTail& t) { return read_only_parameters(t.model->params); },
                             "A copy of the parameters, read-only (ReadOnlyParameters): to change one, build a new "
                             "tail from a changed copy, p = tail.params.copy(); p.g = 0.0; usrt.Tail(p).")
      .def("__repr__",
           [](const PyTail& t) {
             return py::str("usrt.Tail(n_links={}, n_segments={}, tie_off={})")
                 .format(t.model->n, t.model->n_segments, py::cast(t.model->params.tie_off))
                 .cast<std::string>();
           })
      .def_property_readonly("n_links", [](const PyTail& t) { return t.model->n; })
      .def_property_readonly("n_segments", [](const PyTail& t) { return t.model->n_segments; })
      .def_property_readonly("nq", [](const PyTail& t) { return t.model->nq; })
      .def("kinematics", [](PyTail& t, const py::handle& q) { return kinematics_dict(t, configuration(t, q)); },
           py::arg("q"),
           "Positions for plotting (global frame, m): joints (n,3), disks (n+1,3) with disk 0 the module, coms "
           "(n,3), holes (n+1,3,3) [disk, cable, xyz], rotations (n+1,3,3), pitch_axes and yaw_axes (n,3), "
           "spring_lower and spring_upper anchors (n,3).")
      .def("cable_displacements",
           [](PyTail& t, const py::handle& q) {
             at(t, configuration(t, q));
             MatrixX delta(kCablesPerSegment, t.model->n_segments);
             cable_displacements(*t.model, t.data, delta);
             return cv::to_numpy(delta);
           },
           py::arg("q"), "delta (3, n_segments), m: growth of each cable's path (> 0: the motor pays out).")
      .def("cable_jacobian",
           [](PyTail& t, const py::handle& q) {
             at(t, configuration(t, q));
             MatrixX J(kCablesPerSegment * t.model->n_segments, t.model->nq);
             cable_jacobian(*t.model, t.data, J);
             return cv::to_numpy(J);
           },
           py::arg("q"), "J = d delta / d q, (3 n_segments, nq), analytic.")
      .def("cable_jacobian_dot_qdot",
           [](PyTail& t, const py::handle& q, const py::handle& qd) {
             const VectorX v = configuration(t, qd, "qd");
             at(t, configuration(t, q), true);
             forward_velocity(*t.model, t.data, v);
             VectorX out(kCablesPerSegment * t.model->n_segments);
             cable_jdot_qdot(*t.model, t.data, out);
             return cv::to_numpy(out);
           },
           py::arg("q"), py::arg("qd"), "(dJ/dt) qd, (3 n_segments,), m/s^2: delta'' = J qdd + this.")
      .def("mass_matrix",
           [](PyTail& t, const py::handle& q) {
             forward_kinematics(*t.model, t.data, configuration(t, q));
             MatrixX M(t.model->nq, t.model->nq);
             mass_matrix(*t.model, t.data, M);
             return cv::to_numpy(M);
           },
           py::arg("q"), "M(q), (nq, nq), kg m^2: composite-rigid-body algorithm.")
      .def("bias_forces",
           [](PyTail& t, const py::handle& q, const py::handle& qd) {
             const VectorX v = configuration(t, qd, "qd");
             forward_kinematics(*t.model, t.data, configuration(t, q));
             forward_velocity(*t.model, t.data, v);
             VectorX h(t.model->nq);
             bias_forces(*t.model, t.data, h);
             return cv::to_numpy(h);
           },
           py::arg("q"), py::arg("qd"), "h(q, qd), (nq,), N m: the inertia rows are -(M qdd + h).")
      .def("joint_equations",
           [](PyTail& t, const py::handle& q, const py::handle& qd, const py::handle& qdd, const py::handle& T,
              const py::object& base) {
             const VectorX vq = configuration(t, q), vqd = configuration(t, qd, "qd"),
                           vqdd = configuration(t, qdd, "qdd");
             const MatrixX mT = tensions(t, T);
             if (!base.is_none() && !py::isinstance<BasePose>(base)) throw py::type_error("base: expected a usrt.BasePose");
             VectorX out(t.model->nq);
             t.data.base = base.is_none() ? level_base(*t.model) : base_state(*t.model, base.cast<const BasePose&>());
             joint_equations(*t.model, t.data, vq, vqd, vqdd, mT, out);
             t.data.base = level_base(*t.model);
             return cv::to_numpy(out);
           },
           py::arg("q"), py::arg("qd"), py::arg("qdd"), py::arg("T"), py::arg("base") = py::none(),
           "Residual of the joint equations (nq,), N m: gravity + springs + damping + stop + cables + inertia, "
           "projected on the pitch and yaw axes (rows ordered like q). T (3, n_segments), N. base: the BasePose "
           "of a moving or tilted base (default the still, level one): its gravity and motion enter gravity and "
           "inertia.")
      .def("static_forces",
           [](PyTail& t, const py::handle& q, const py::handle& T, const py::object& delta_rate) {
             VectorX out(t.model->nq);
             const MatrixX rate = rates(t, delta_rate);
             static_forces(*t.model, t.data, configuration(t, q), tensions(t, T), out, nullptr,
                           rate.size() ? &rate : nullptr);
             return cv::to_numpy(out);
           },
           py::arg("q"), py::arg("T"), py::arg("delta_rate") = py::none(),
           "Static joint rows (nq,): gravity + springs + stop - J^T T; with mu_cable > 0 the cables' rows "
           "carry the chord tensions at the cable rates delta_rate (3, n_segments), m/s (None: still).")
      .def("static_stiffness",
           [](PyTail& t, const py::handle& q, const py::handle& T, const py::object& delta_rate) {
             VectorX out(t.model->nq);
             MatrixX K(t.model->nq, t.model->nq);
             const MatrixX rate = rates(t, delta_rate);
             static_forces(*t.model, t.data, configuration(t, q), tensions(t, T), out, &K,
                           rate.size() ? &rate : nullptr);
             return cv::to_numpy(K);
           },
           py::arg("q"), py::arg("T"), py::arg("delta_rate") = py::none(),
           "d(static_forces)/dq at fixed T and rates, (nq, nq): the Newton Jacobian block.")
      .def("gravity_forces",
           [](PyTail& t, const py::handle& q) {
             forward_kinematics(*t.model, t.data, configuration(t, q));
             VectorX out = VectorX::Zero(t.model->nq);
             add_gravity_forces(*t.model, t.data, out);
             return cv::to_numpy(out);
           },
           py::arg("q"), "Gravity rows (nq,), N m.")
      .def("spring_forces",
           [](PyTail& t, const py::handle& q) {
             const VectorX vq = configuration(t, q);
             at(t, vq);
             VectorX out = VectorX::Zero(t.model->nq);
             add_spring_and_stop_forces(*t.model, t.data, out);
             return cv::to_numpy(out);
           },
           py::arg("q"), "Extension-spring, compression-spring and stop rows (nq,), N m.")
      .def("damping_forces",
           [](PyTail& t, const py::handle& q, const py::handle& qd) {
             const VectorX vq = configuration(t, q), vqd = configuration(t, qd, "qd");
             at(t, vq);
             forward_velocity(*t.model, t.data, vqd);
             VectorX out = VectorX::Zero(t.model->nq);
             add_damping_forces(*t.model, t.data, out);
             return cv::to_numpy(out);
           },
           py::arg("q"), py::arg("qd"), "Joint and stop damping rows (nq,), N m.")
      .def("cable_forces",
           [](PyTail& t, const py::handle& q, const py::handle& T) {
             const MatrixX mT = tensions(t, T);
             at(t, configuration(t, q));
             VectorX out = VectorX::Zero(t.model->nq);
             add_cable_forces(*t.model, t.data, mT, out);
             return cv::to_numpy(out);
           },
           py::arg("q"), py::arg("T"), "Cable rows -J^T T (nq,), N m.")
      .def("potential_energy",
           [](PyTail& t, const py::handle& q) {
             at(t, configuration(t, q));
             return potential_energy(*t.model, t.data);
           },
           py::arg("q"), "Gravity + extension + compression spring + stop potential, J.")
      .def("kinetic_energy",
           [](PyTail& t, const py::handle& q, const py::handle& qd) {
             const VectorX v = configuration(t, qd, "qd");
             forward_kinematics(*t.model, t.data, configuration(t, q));
             forward_velocity(*t.model, t.data, v);
             return kinetic_energy(*t.model, t.data);
           },
           py::arg("q"), py::arg("qd"), "Kinetic energy of the links, J.")
      .def("energy",
           [](PyTail& t, const py::handle& q, const py::handle& qd) {
             const VectorX vq = configuration(t, q), v = configuration(t, qd, "qd");
             return total_energy(*t.model, t.data, vq, v);
           },
           py::arg("q"), py::arg("v"), "Kinetic + gravity + spring + stop potential, J.");
}

}  // namespace usrt
