// Second time derivative of a cable chord in subsegment i, from the joint's angles,
// rates and accelerations (frame i-1): with u = h_lower - Q p, omega = phi' e_y +
// theta' Q e_x and alpha = phi'' e_y + theta'' Q e_x + theta' phi' (e_y x Q e_x),
//   u' = -omega x Q p,  u'' = -(alpha x Q p + omega x (omega x Q p)),
//   ell'' = (|u'|^2 + u . u'' - (u_hat . u')^2) / ell.
// Summed over a cable's subsegments it is J qdd + Jdot qd; templated for AutoDiff.
// chord_motion is the plain-double path for all three cables of a subsegment at once,
// from the joint's cosines and sines: a chord depends on its own joint only, so the
// cable targets, the residual's cable rows and the root functions need no chain pass.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "usrt/subsegment.hpp"

namespace usrt {

template <class S>
S chord_acceleration(const SubsegmentGeometry& g, int j, const S& phi, const S& theta, const S& dphi,
                     const S& dtheta, double ddphi, double ddtheta) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using V3 = Eigen::Matrix<S, 3, 1>;
  const S cp = cos(phi), sp = sin(phi), ct = cos(theta), st = sin(theta);
  Eigen::Matrix<S, 3, 3> Q;
  Q << cp, sp * st, sp * ct, S(0.0), ct, -st, -sp, cp * st, cp * ct;
  const V3 ey(S(0.0), S(1.0), S(0.0));
  const V3 yaw = Q.col(0);
  const V3 qp = Q * g.hole_upper[j].cast<S>();
  const V3 u = g.hole_lower[j].cast<S>() - qp;
  const V3 omega = dphi * ey + dtheta * yaw;
  const V3 alpha = S(ddphi) * ey + S(ddtheta) * yaw + dtheta * dphi * ey.cross(yaw);
  const V3 du = -omega.cross(qp);
  const V3 ddu = -(alpha.cross(qp) + omega.cross(omega.cross(qp)));
  const S ell = sqrt(u.squaredNorm());
  const S rate = u.dot(du) / ell;
  return (du.squaredNorm() + u.dot(ddu) - rate * rate) / ell;
}

struct ChordMotion {
  double ell = 0, rate = 0, accel = 0;  // length and its first two time derivatives
};

inline void chord_motion(const SubsegmentGeometry& g, const JointTrig& tr, double dphi, double dtheta, double ddphi,
                         double ddtheta, std::array<ChordMotion, 3>& out) {
  using Eigen::Vector3d;
  const Eigen::Matrix3d Q = joint_rotation(tr);
  const Vector3d ey = Vector3d::UnitY(), yaw = Q.col(0);
  const Vector3d omega = dphi * ey + dtheta * yaw;
  const Vector3d alpha = ddphi * ey + ddtheta * yaw + dtheta * dphi * ey.cross(yaw);
  for (int j = 0; j < 3; ++j) {
    const Vector3d qp = Q * g.hole_upper[j];
    const Vector3d u = g.hole_lower[j] - qp;
    const Vector3d w_qp = omega.cross(qp);
    const Vector3d du = -w_qp;
    const Vector3d ddu = -(alpha.cross(qp) + omega.cross(w_qp));
    const double ell = u.norm(), rate = u.dot(du) / ell;
    out[j] = {ell, rate, (du.squaredNorm() + u.dot(ddu) - rate * rate) / ell};
  }
}

// Chord lengths only, for all three cables of a subsegment.
inline void chord_lengths(const SubsegmentGeometry& g, const JointTrig& tr, std::array<double, 3>& ell) {
  const Eigen::Matrix3d Q = joint_rotation(tr);
  for (int j = 0; j < 3; ++j) ell[j] = (g.hole_lower[j] - Q * g.hole_upper[j]).norm();
}

}  // namespace usrt
