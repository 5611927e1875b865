// The tail on a robot body (docs/model.md section 8): usrt.BasePose, BaseMotion, Body, BodyState
// and Tail.body_wrench.
#include <pybind11/stl.h>

#include "convert.hpp"
#include "py_mount.hpp"
#include "py_tail.hpp"
#include "usrt/body_wrench.hpp"
#include "usrt/forward.hpp"
#include "usrt/inertia.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

namespace py = pybind11;
namespace cv = py_convert;

namespace {

Eigen::Vector3d vector3(const py::object& obj, const char* name) {
  return obj.is_none() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(cv::vector(obj, name, 3));
}

// a unit quaternion from orientation (w, x, y, z) or rpy (roll, pitch, yaw), identity if neither
Eigen::Quaterniond orientation_of(const py::object& orientation, const py::object& rpy) {
  if (!orientation.is_none() && !rpy.is_none()) throw py::value_error("give orientation or rpy, not both");
  if (!rpy.is_none()) {
    const VectorX a = cv::vector(rpy, "rpy", 3);
    return quaternion_from_rpy(a[0], a[1], a[2]);
  }
  if (orientation.is_none()) return Eigen::Quaterniond::Identity();
  const VectorX q = cv::vector(orientation, "orientation", 4);
  if (std::abs(q.norm() - 1.0) > 1e-6)
    throw py::value_error("orientation: |q| = " + std::to_string(q.norm()) + ", not a unit quaternion (w, x, y, z)");
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
}

py::array_t<double> coefficients(const Eigen::Quaterniond& q) {
  return cv::to_numpy(VectorX((VectorX(4) << q.w(), q.x(), q.y(), q.z()).finished()));
}

py::array_t<double> numpy3(const Eigen::Vector3d& v) { return cv::to_numpy(VectorX(v)); }

std::string format(const Eigen::Vector3d& v) {
  return py::str("({:.6g}, {:.6g}, {:.6g})").format(v.x(), v.y(), v.z()).cast<std::string>();
}

// the times of a BaseMotion argument: one per row of q (or one for 1-D q)
VectorX times(const py::object& t, Eigen::Index rows, bool batch) {
  if (t.is_none()) throw py::value_error("t: the time(s) at which a BaseMotion is taken, needed with one");
  if (!batch) return VectorX::Constant(1, t.cast<double>());
  return cv::vector(t, "t", rows);
}

}  // namespace

namespace py_mount {

BaseState still_base(const TailModel& model, const py::object& base) {
  if (base.is_none()) return level_base(model);
  if (py::isinstance<BaseMotion>(base)) {
    const BaseMotion& b = base.cast<const BaseMotion&>();
    if (!b.is_still())
      throw py::value_error("base: this BaseMotion moves (it rotates or accelerates); statics takes a still base "
                            "(BaseMotion.still) and its gravity alone: use the dynamic model");
    return b.state(model, std::isfinite(b.t_begin()) ? b.t_begin() : 0.0);
  }
  if (py::isinstance<BasePose>(base)) return base_state(model, base.cast<const BasePose&>());
  throw py::type_error("base: expected a usrt.BasePose or a still usrt.BaseMotion");
}

Mount mount(const py::object& base, const py::object& body, const py::object& body_state) {
  Mount m;
  if (!base.is_none()) {
    if (!py::isinstance<BaseMotion>(base)) throw py::type_error("base: expected a usrt.BaseMotion");
    m.base = &base.cast<const BaseMotion&>();
  }
  if (!body_state.is_none() && body.is_none()) throw py::value_error("body_state: only with body");
  if (!body.is_none()) {
    if (!py::isinstance<Body>(body)) throw py::type_error("body: expected a usrt.Body");
    if (!base.is_none()) throw py::value_error("base and body: a prescribed base or a floating body, not both");
    m.body = &body.cast<const Body&>();
    if (!body_state.is_none()) {
      if (!py::isinstance<BodyState>(body_state)) throw py::type_error("body_state: expected a usrt.BodyState");
      m.body_state = body_state.cast<BodyState>();
    }
  }
  return m;
}

}  // namespace py_mount

void expose_body(py::module_& m) {
  py::class_<BasePose>(m, "BasePose", R"doc(
The base's pose and motion at one instant (docs/model.md section 8): orientation R_b
(world <- base) as a unit quaternion (w, x, y, z) -- or rpy, the robot's roll, pitch,
yaw in rad, R_b = Rx(yaw) Ry(pitch) Rz(roll) -- position and velocity of o_1 (m, m/s,
world axes), and in base axes its acceleration A = R_b^T p_b'' (m/s^2), angular velocity
Omega (rad/s) and angular acceleration (rad/s^2). All zero (and level) by default.
)doc")
      .def(py::init([](const py::object& orientation, const py::object& rpy, const py::object& position,
                       const py::object& velocity, const py::object& acceleration, const py::object& angular_velocity,
                       const py::object& angular_acceleration) {
             BasePose p;
             p.orientation = orientation_of(orientation, rpy);
             p.position = vector3(position, "position");
             p.velocity = vector3(velocity, "velocity");
             p.acceleration = vector3(acceleration, "acceleration");
             p.angular_velocity = vector3(angular_velocity, "angular_velocity");
             p.angular_acceleration = vector3(angular_acceleration, "angular_acceleration");
             return p;
           }),
           py::kw_only(), py::arg("orientation") = py::none(), py::arg("rpy") = py::none(),
           py::arg("position") = py::none(), py::arg("velocity") = py::none(), py::arg("acceleration") = py::none(),
           py::arg("angular_velocity") = py::none(), py::arg("angular_acceleration") = py::none())
      .def_property_readonly("orientation", [](const BasePose& p) { return coefficients(p.orientation); },
                             "(4,) unit quaternion w, x, y, z of R_b (world <- base)")
      .def_property_readonly("rotation", [](const BasePose& p) { return cv::to_numpy(MatrixX(p.orientation.toRotationMatrix())); },
                             "(3, 3) R_b, world <- base")
      .def_property_readonly("rpy", [](const BasePose& p) { return numpy3(rpy_from_quaternion(p.orientation)); },
                             "(3,) rad, the orientation's roll, pitch, yaw (pitch within +-90 degrees)")
      .def_property_readonly("position", [](const BasePose& p) { return numpy3(p.position); }, "(3,) m, o_1 in the world")
      .def_property_readonly("velocity", [](const BasePose& p) { return numpy3(p.velocity); }, "(3,) m/s, world axes")
      .def_property_readonly("acceleration", [](const BasePose& p) { return numpy3(p.acceleration); },
                             "(3,) m/s^2, A = R_b^T p_b'', base axes")
      .def_property_readonly("angular_velocity", [](const BasePose& p) { return numpy3(p.angular_velocity); },
                             "(3,) rad/s, Omega, base axes")
      .def_property_readonly("angular_acceleration", [](const BasePose& p) { return numpy3(p.angular_acceleration); },
                             "(3,) rad/s^2, base axes")
      .def("__repr__", [](const BasePose& p) {
        const Eigen::Quaterniond& q = p.orientation;
        return py::str("usrt.BasePose(orientation=({:.6g}, {:.6g}, {:.6g}, {:.6g}), position={}, angular_velocity={}, "
                       "acceleration={})")
            .format(q.w(), q.x(), q.y(), q.z(), format(p.position), format(p.angular_velocity), format(p.acceleration))
            .cast<std::string>();
      });

  py::class_<BaseMotion>(m, "BaseMotion", R"doc(
A prescribed motion of the base (docs/model.md section 8): samples at t (s, increasing) of
the position of o_1 (n, 3) m in the world (default: the origin throughout) and the
orientation, as unit quaternions w, x, y, z (n, 4), sign-continuous, or as roll, pitch,
yaw (n, 3) rad (see BasePose). Interpolated C4: each position coordinate and each
quaternion component by a quintic spline, the quaternion projected back onto the unit
sphere; Omega, Omega' and A are that interpolant's derivatives in closed form (C2).
Consecutive orientations may differ by at most 90 degrees.
)doc")
      .def(py::init([](const py::handle& t, const py::object& position, const py::object& orientation,
                       const py::object& rpy) {
             const cv::CArray ta = cv::CArray::ensure(t);
             if (!ta || ta.ndim() != 1) throw py::value_error("t: expected a 1-D array of times");
             const VectorX tv = cv::vector(t, "t", ta.shape(0));
             const Eigen::Index n = tv.size();
             if (!orientation.is_none() && !rpy.is_none()) throw py::value_error("give orientation or rpy, not both");
             const MatrixX x = position.is_none() ? MatrixX::Zero(n, 3) : cv::matrix(position, "position", n, 3);
             MatrixX q;
             if (!rpy.is_none()) {
               q = BaseMotion::quaternions_from_rpy(cv::matrix(rpy, "rpy", n, 3));
             } else if (!orientation.is_none()) {
               q = cv::matrix(orientation, "orientation", n, 4);
             } else {
               q = MatrixX::Zero(n, 4);
               q.col(0).setOnes();
             }
             return BaseMotion(tv, x, q);
           }),
           py::arg("t"), py::kw_only(), py::arg("position") = py::none(), py::arg("orientation") = py::none(),
           py::arg("rpy") = py::none())
      .def_static(
          "still",
          [](const py::object& rpy, const py::object& orientation, const py::object& position) {
            return BaseMotion::still(orientation_of(orientation, rpy), vector3(position, "position"));
          },
          py::kw_only(), py::arg("rpy") = py::none(), py::arg("orientation") = py::none(), py::arg("position") = py::none(),
          "A base held still (tilted by rpy or orientation) at any time.")
      .def("at",
           [](const BaseMotion& b, double t) {
             if (!(t >= b.t_begin() && t <= b.t_end()))
               throw py::value_error("t = " + std::to_string(t) + " s: outside the base motion's [" +
                                     std::to_string(b.t_begin()) + ", " + std::to_string(b.t_end()) + "] s");
             return b.pose(t);
           },
           py::arg("t"), "The BasePose at t (s).")
      .def_property_readonly("t_begin", &BaseMotion::t_begin, "s; -inf for a still base")
      .def_property_readonly("t_end", &BaseMotion::t_end, "s; inf for a still base")
      .def_property_readonly("is_still", &BaseMotion::is_still,
                             "no rotation and no acceleration (held still, or moving uniformly): what statics takes");

  py::class_<Body>(m, "Body", R"doc(
A rigid body carrying the tail (docs/model.md section 8): mass (kg), inertia (3, 3) about
its centre of mass in base axes (kg m^2; a (3,) array is the diagonal), com (3,) the
centre of mass in base axes from o_1 (m).
)doc")
      .def(py::init([](double mass, const py::handle& inertia, const py::object& com) {
             Body b;
             b.mass = mass;
             const cv::CArray a = cv::CArray::ensure(inertia);
             if (a && a.ndim() == 1)
               b.inertia = cv::vector(inertia, "inertia", 3).asDiagonal();
             else
               b.inertia = cv::matrix(inertia, "inertia", 3, 3);
             b.com = vector3(com, "com");
             b.validate();
             return b;
           }),
           py::arg("mass"), py::arg("inertia"), py::arg("com") = py::none())
      .def_readonly("mass", &Body::mass)
      .def_property_readonly("inertia", [](const Body& b) { return cv::to_numpy(MatrixX(b.inertia)); })
      .def_property_readonly("com", [](const Body& b) { return numpy3(b.com); })
      .def("__repr__", [](const Body& b) {
        return py::str("usrt.Body(mass={:.6g}, com={})").format(b.mass, format(b.com)).cast<std::string>();
      });

  py::class_<BodyState>(m, "BodyState", R"doc(
A floating body's pose and twist, those of the base frame: position of o_1 (m, world),
orientation (unit quaternion w, x, y, z, or rpy as in BasePose), velocity of o_1 (m/s,
world axes; MuJoCo's free-joint convention) and angular velocity (rad/s, base axes).
)doc")
      .def(py::init([](const py::object& position, const py::object& orientation, const py::object& rpy,
                       const py::object& velocity, const py::object& angular_velocity) {
             BodyState s;
             s.position = vector3(position, "position");
             s.orientation = orientation_of(orientation, rpy);
             s.velocity = vector3(velocity, "velocity");
             s.angular_velocity = vector3(angular_velocity, "angular_velocity");
             return s;
           }),
           py::kw_only(), py::arg("position") = py::none(), py::arg("orientation") = py::none(),
           py::arg("rpy") = py::none(), py::arg("velocity") = py::none(), py::arg("angular_velocity") = py::none())
      .def_property_readonly("position", [](const BodyState& s) { return numpy3(s.position); })
      .def_property_readonly("orientation", [](const BodyState& s) { return coefficients(s.orientation); })
      .def_property_readonly("rpy", [](const BodyState& s) { return numpy3(rpy_from_quaternion(s.orientation)); },
                             "(3,) rad, the orientation's roll, pitch, yaw (as BasePose.rpy)")
      .def_property_readonly("velocity", [](const BodyState& s) { return numpy3(s.velocity); })
      .def_property_readonly("angular_velocity", [](const BodyState& s) { return numpy3(s.angular_velocity); });

  auto tail = py::reinterpret_borrow<py::class_<PyTail>>(m.attr("Tail"));
  tail.def(
      "body_wrench",
      [](PyTail& t, const py::handle& q, const py::object& v, const py::object& vdot, const py::object& base,
         const py::object& time) {
        const TailModel& mdl = *t.model;
        const cv::CArray qa = cv::CArray::ensure(q);
        const bool batch = qa && qa.ndim() == 2;
        const Eigen::Index rows = batch ? qa.shape(0) : 1;
        auto states = [&](const py::object& x, const char* name) {
          if (x.is_none()) return MatrixX(MatrixX::Zero(rows, mdl.nq));
          return batch ? cv::matrix(x, name, rows, mdl.nq) : MatrixX(cv::vector(x, name, mdl.nq).transpose());
        };
        const MatrixX Q = batch ? cv::matrix(q, "q", rows, mdl.nq) : MatrixX(cv::vector(q, "q", mdl.nq).transpose());
        const MatrixX V = states(v, "v"), A = states(vdot, "vdot");
        const bool dynamic = !v.is_none() || !vdot.is_none();
        const BaseMotion* motion = nullptr;
        VectorX when;
        BaseState state = level_base(mdl);
        if (py::isinstance<BaseMotion>(base)) {
          motion = &base.cast<const BaseMotion&>();
          when = times(time, rows, batch);
          for (Eigen::Index s = 0; s < when.size(); ++s)
            if (!(when[s] >= motion->t_begin() && when[s] <= motion->t_end()))
              throw py::value_error("t[" + std::to_string(s) + "] = " + std::to_string(when[s]) +
                                    " s: outside the base motion's time range");
        } else if (py::isinstance<BasePose>(base)) {
          state = base_state(mdl, base.cast<const BasePose&>());
        } else if (!base.is_none()) {
          throw py::type_error("base: expected a usrt.BasePose or a usrt.BaseMotion (with t)");
        }
        if (!time.is_none() && motion == nullptr) throw py::value_error("t: only with a BaseMotion");
        MatrixX out(rows, 6);
        TailData& d = t.data;
        for (Eigen::Index s = 0; s < rows; ++s) {
          d.base = motion != nullptr ? motion->state(mdl, when[s]) : state;
          forward_kinematics(mdl, d, Q.row(s).transpose());
          if (!dynamic && d.base.angular_velocity.isZero(0) && d.base.angular_acceleration.isZero(0) &&
              d.base.acceleration.isZero(0)) {
            out.row(s) = static_body_wrench(mdl, d).transpose();
            continue;
          }
          forward_velocity(mdl, d, V.row(s).transpose());
          forward_acceleration(mdl, d, A.row(s).transpose());
          out.row(s) = body_wrench(mdl, d).transpose();
        }
        d.base = level_base(mdl);
        if (batch) return cv::to_numpy(out);
        return cv::to_numpy(VectorX(out.row(0).transpose()));
      },
      py::arg("q"), py::arg("v") = py::none(), py::arg("vdot") = py::none(), py::arg("base") = py::none(),
      py::arg("t") = py::none(), R"doc(
The force and moment the tail exerts on the body that carries it (docs/model.md section 8),
[F_x, F_y, F_z, M_x, M_y, M_z] in N and N m, about o_1 in base axes: (6,) for q (nq,), or
(n, 6) for q (n, nq). v and vdot (rad/s, rad/s^2; default zero: statics, the weight and its
moment) are the joint velocities and accelerations. base: a BasePose, or a BaseMotion taken
at t (s; one time per row of q); default the still, level base.
)doc");
}

}  // namespace usrt
