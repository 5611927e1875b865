// Second time derivative of a cable chord in subsegment i, from the joint's angles,
// rates and accelerations (frame i-1): with u = h_lower - Q p, omega = phi' e_y +
// theta' Q e_x and alpha = phi'' e_y + theta'' Q e_x + theta' phi' (e_y x Q e_x),
//   u' = -omega x Q p,  u'' = -(alpha x Q p + omega x (omega x Q p)),
//   ell'' = (|u'|^2 + u . u'' - (u_hat . u')^2) / ell.
// Summed over a cable's subsegments it is J qdd + Jdot qd; templated for AutoDiff.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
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

}  // namespace usrt
