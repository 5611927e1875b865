// Spatial vectors (Featherstone): [angular; linear] 6-vectors in base axes about o_1 --
// motions (velocities, accelerations) and forces (momenta, wrenches) -- their cross
// products and a rigid body's spatial inertia. What inertia_derivatives.hpp and
// floating_body.hpp write their algebra in.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace usrt::spatial {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

inline Vector6 join(const Eigen::Vector3d& top, const Eigen::Vector3d& bottom) {
  Vector6 x;
  x << top, bottom;
  return x;
}

inline Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

// a x b of two motions
inline Vector6 cross_motion(const Vector6& a, const Vector6& b) {
  const Eigen::Vector3d w = a.head<3>(), v = a.tail<3>();
  return join(w.cross(b.head<3>()), w.cross(b.tail<3>()) + v.cross(b.head<3>()));
}

// a x* f of a motion and a force
inline Vector6 cross_force(const Vector6& a, const Vector6& f) {
  const Eigen::Vector3d w = a.head<3>(), v = a.tail<3>();
  return join(w.cross(f.head<3>()) + v.cross(f.tail<3>()), w.cross(f.tail<3>()));
}

// a rigid body's spatial inertia about the origin from its mass, centre of mass and
// rotational inertia about the centre of mass
inline Matrix6 inertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& Ic) {
  const Eigen::Matrix3d C = skew(c);
  Matrix6 I;
  I.topLeftCorner<3, 3>() = Ic - m * C * C;
  I.topRightCorner<3, 3>() = m * C;
  I.bottomLeftCorner<3, 3>() = -m * C;
  I.bottomRightCorner<3, 3>() = m * Eigen::Matrix3d::Identity();
  return I;
}

}  // namespace usrt::spatial
