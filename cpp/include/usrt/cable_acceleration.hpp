// Length, rate and acceleration of the three cable chords of subsegment i, from the
// joint's cosines and sines, rates and accelerations (frame i-1): with u = h_lower - Q p,
// omega = phi' e_y + theta' Q e_x and alpha = phi'' e_y + theta'' Q e_x + theta' phi' (e_y x Q e_x),
//   u' = -omega x Q p,  u'' = -(alpha x Q p + omega x (omega x Q p)),
//   ell' = u_hat . u',  ell'' = (|u'|^2 + u . u'' - ell'^2) / ell.
// Summed over a cable's subsegments they are delta, J qd and J qdd + Jdot qd. A chord
// depends on its own joint only, so the cable targets, the residual's cable rows and the
// root functions need no chain pass, and the Jacobian's cable rows are 2 x 2 blocks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "usrt/model.hpp"

namespace usrt {

template <class S>
struct ChordMotionOf {
  S ell = S(0.0), rate = S(0.0), accel = S(0.0);  // length and its first two time derivatives
};
using ChordMotion = ChordMotionOf<double>;

namespace detail {
template <class S>
void chord_motion(const SubsegmentGeometry& g, const S& cp, const S& sp, const S& ct, const S& st, double dphi,
                  double dtheta, double ddphi, double ddtheta, std::array<ChordMotionOf<S>, 3>& out) {
  using std::sqrt;
  using V3 = Eigen::Matrix<S, 3, 1>;
  Eigen::Matrix<S, 3, 3> Q;  // RY(phi) RX(theta)
  Q << cp, sp * st, sp * ct, S(0.0), ct, -st, -sp, cp * st, cp * ct;
  const V3 yaw = Q.col(0);
  V3 omega = S(dtheta) * yaw, alpha = S(ddtheta) * yaw;
  omega.y() += S(dphi);
  alpha.y() += S(ddphi);
  alpha += S(dtheta * dphi) * V3(yaw.z(), S(0.0), -yaw.x());  // e_y x yaw
  for (int j = 0; j < 3; ++j) {
    const V3 qp = Q * g.hole_upper[j].template cast<S>();
    const V3 u = g.hole_lower[j].template cast<S>() - qp;
    const V3 w_qp = omega.cross(qp);  // -u'
    const V3 ddu = -(alpha.cross(qp) + omega.cross(w_qp));
    const S ell = sqrt(u.squaredNorm()), rate = -u.dot(w_qp) / ell;
    out[j].ell = ell;
    out[j].rate = rate;
    out[j].accel = (w_qp.squaredNorm() + u.dot(ddu) - rate * rate) / ell;
  }
}
}  // namespace detail

inline void chord_motion(const SubsegmentGeometry& g, const JointTrig& tr, double dphi, double dtheta, double ddphi,
                         double ddtheta, std::array<ChordMotion, 3>& out) {
  detail::chord_motion<double>(g, tr.cp, tr.sp, tr.ct, tr.st, dphi, dtheta, ddphi, ddtheta, out);
}

// ell' and ell'' of the chords in `mask` (bit j: chord j) from the chords as forward_position
// left them at q (ell, grad ell, Q p): ell' = grad . q', and ell'' = grad . q'' + q'^T H q' with
// the quadratic part from u' and the rate-product part of u''. The rest are left as they were.
inline void chord_motion_at(const SubsegmentGeometry& g, const ChordState& s, const JointTrig& tr, int mask,
                            double dphi, double dtheta, double ddphi, double ddtheta, std::array<ChordMotion, 3>& out) {
  using Eigen::Vector3d;
  const Vector3d yaw(tr.cp, 0.0, -tr.sp);  // Q e_x
  const Vector3d omega(dtheta * yaw.x(), dphi, dtheta * yaw.z());
  const Vector3d alpha_vv = dtheta * dphi * Vector3d(yaw.z(), 0.0, -yaw.x());  // theta' phi' (e_y x yaw)
  for (int j = 0; j < 3; ++j) {
    if (!(mask >> j & 1)) continue;
    const Vector3d& qp = s.hole_rotated[j];
    const Vector3d u = g.hole_lower[j] - qp;
    const Vector3d w_qp = omega.cross(qp);  // -u'
    const double rate = s.dell[j][0] * dphi + s.dell[j][1] * dtheta;
    const double quadratic = (w_qp.squaredNorm() - u.dot(alpha_vv.cross(qp) + omega.cross(w_qp)) - rate * rate) / s.ell[j];
    out[j] = {s.ell[j], rate, s.dell[j][0] * ddphi + s.dell[j][1] * ddtheta + quadratic};
  }
}

// d ell'' / d(phi_i, theta_i) at fixed rates and accelerations, per chord (AutoDiff in two
// directions, seeded with the derivatives of the trig values). d ell'' / d(rates) is
// 2 H (phi', theta') with H the chord's Hessian, since ell'' = grad . q'' + q'^T H q'.
inline void chord_acceleration_gradients(const SubsegmentGeometry& g, const JointTrig& t, double dphi, double dtheta,
                                         double ddphi, double ddtheta, std::array<Vector2, 3>& grad) {
  const TrigAD2 a(t);
  std::array<ChordMotionOf<AD2>, 3> m;
  detail::chord_motion<AD2>(g, a.cp, a.sp, a.ct, a.st, dphi, dtheta, ddphi, ddtheta, m);
  for (int j = 0; j < 3; ++j) grad[j] = m[j].accel.derivatives();
}

// Chord lengths only, of the chords in `mask` (bit j: chord j); the rest are left as they were.
inline void chord_lengths(const SubsegmentGeometry& g, const JointTrig& tr, int mask, std::array<double, 3>& ell) {
  const Eigen::Matrix3d Q = joint_rotation(tr);
  for (int j = 0; j < 3; ++j)
    if (mask >> j & 1) ell[j] = (g.hole_lower[j] - Q * g.hole_upper[j]).norm();
}

}  // namespace usrt
