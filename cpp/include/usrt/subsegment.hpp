// Subsegment i (between disk i-1 and disk i) seen from frame i-1 with origin at joint i.
// Everything internal to it -- the three cable chords (cables.hpp), the extension spring
// (extension_spring.hpp), the compression spring (compression_spring.hpp) and the stop
// (joint_stop.hpp) -- depends on (phi_i, theta_i) alone, so its gradients and Hessians are
// 2 x 2 blocks. This file holds what those loads share: the subsegment's constant geometry,
// the joint's rotation and bend angle for any scalar, and the scalar types. The loads are
// templated on the scalar so that Eigen's forward AutoDiff in two directions (AD2) yields
// exact second derivatives of the analytic first derivatives.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

// The subsegment's loads are evaluated in one pass (forward.cpp): inlined there, their shared
// rotation and trig values stay in registers, and with their outputs declared unaliased
// the geometry is not read again after every store.
#define USRT_INLINE [[gnu::always_inline]] inline
#define USRT_RESTRICT __restrict__

namespace usrt {

using Vector2 = Eigen::Vector2d;
using Matrix2 = Eigen::Matrix2d;
using AD2 = Eigen::AutoDiffScalar<Eigen::Vector2d>;

template <class S>
using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;

struct SubsegmentGeometry {
  std::array<Eigen::Vector3d, 3> hole_lower;  // m, holes of disk i-1, frame i-1, from o_i
  std::array<Eigen::Vector3d, 3> hole_upper;  // m, holes of disk i, frame i, from o_i
  Eigen::Vector3d anchor_lower;               // m, extension-spring anchor a_i, frame i-1, from o_i
  Eigen::Vector3d anchor_upper;               // m, extension-spring anchor b_i, frame i, from o_i
  double k_ex = 0, l_spg0 = 0, f_spg0 = 0;    // N/m, m, N
  double k_cp = 0;                            // N m/rad
  double beta_lim = 0, k0 = 0, c1 = 0;        // rad, N m/rad, N m s/rad^2
};

// cos and sin of a joint's two angles, shared by the chain and the subsegment passes
struct JointTrig {
  double cp = 1, sp = 0, ct = 1, st = 0;
};

// Q_i = RY(phi_i) RX(theta_i), the relative rotation of frame i in frame i-1 (docs/model.md section 1)
inline Eigen::Matrix3d joint_rotation(const JointTrig& t) {
  Eigen::Matrix3d Q;
  Q << t.cp, t.sp * t.st, t.sp * t.ct, 0.0, t.ct, -t.st, -t.sp, t.cp * t.st, t.cp * t.ct;
  return Q;
}

inline double value_of(double x) { return x; }
inline double value_of(const AD2& x) { return x.value(); }

// atan2 for both scalars; Eigen's for AutoDiff returns dynamic-size derivatives (a heap
// allocation), this one the same arithmetic in two directions
inline double angle_of(double s, double c) { return std::atan2(s, c); }
inline AD2 angle_of(const AD2& s, const AD2& c) {
  const double squared_hypot = s.value() * s.value() + c.value() * c.value();
  return AD2(std::atan2(s.value(), c.value()),
             Vector2((s.derivatives() * c.value() - s.value() * c.derivatives()) / squared_hypot));
}

// The joint's trig values as AD2, seeded with their derivatives in (phi_i, theta_i).
struct TrigAD2 {
  AD2 cp, sp, ct, st;
  explicit TrigAD2(const JointTrig& t)
      : cp(t.cp, Vector2(-t.sp, 0.0)), sp(t.sp, Vector2(t.cp, 0.0)), ct(t.ct, Vector2(0.0, -t.st)),
        st(t.st, Vector2(0.0, t.ct)) {}
};

// Q_i and its yaw axis Q e_x for the scalar S.
template <class S>
struct JointFrame {
  Eigen::Matrix<S, 3, 3> Q;
  Vec3<S> yaw_axis;
};
template <class S>
USRT_INLINE JointFrame<S> joint_frame(const S& cp, const S& sp, const S& ct, const S& st) {
  JointFrame<S> f;
  f.Q << cp, sp * st, sp * ct, S(0.0), ct, -st, -sp, cp * st, cp * ct;
  f.yaw_axis = f.Q.col(0);
  return f;
}

// |v| d|v(phi,theta)|/d(phi,theta) for a chord v = fixed - Q p: a rotation of p about the
// pitch axis e_y or the yaw axis Q e_x shortens it by axis . (Q p x v / |v|). The caller
// divides by |v| once.
template <class S>
Vec2<S> chord_gradient(const Vec3<S>& qp, const Vec3<S>& v, const Vec3<S>& yaw_axis) {
  const Vec3<S> m = qp.cross(v);
  Vec2<S> g;
  g << -m.y(), -yaw_axis.dot(m);
  return g;
}

// The bend of joint i (docs/model.md section 3): cos beta = cos phi cos theta, and
// sin(beta) grad(beta) = (sin phi cos theta, cos phi sin theta), which is what the
// compression spring and the stop act along. beta / sin(beta) uses the series of
// asin(s)/s where it equals the closed form to machine precision (sin^2 beta < 1e-6), so
// the ratio and its derivatives are smooth and defined at beta = 0; beta is exact there too.
template <class S>
struct JointBend {
  S sin2;            // sin^2 beta
  S beta, ratio;     // rad; beta / sin beta
  Vec2<S> sin_grad;  // sin(beta) d beta / d(phi, theta)
};
constexpr double kBendSeriesBelow = 1e-6;  // sin^2 beta below which beta / sin beta is its series
template <class S>
USRT_INLINE JointBend<S> joint_bend(const S& cp, const S& sp, const S& ct, const S& st) {
  using std::sqrt;
  JointBend<S> b;
  b.sin2 = st * st + sp * sp * ct * ct;
  const S c = cp * ct;
  b.sin_grad << sp * ct, cp * st;
  if (value_of(b.sin2) < kBendSeriesBelow && value_of(c) > 0.0) {
    const S s2 = b.sin2;
    b.ratio = S(1.0) + s2 * (S(1.0 / 6.0) + s2 * (S(3.0 / 40.0) + s2 * S(5.0 / 112.0)));
    b.beta = b.ratio * sqrt(s2);
    return b;
  }
  const S s = sqrt(b.sin2);
  b.beta = angle_of(s, c);
  b.ratio = b.beta / s;
  return b;
}

// A local load's generalised force into its state: the value, and with AD2 its 2 x 2
// derivative.
template <class State>
USRT_INLINE void store_force(const Vec2<double>& f, State& out) {
  out.force = f;
}
template <class State>
USRT_INLINE void store_force(const Vec2<AD2>& f, State& out) {
  out.force << f[0].value(), f[1].value();
  out.stiffness.row(0) = f[0].derivatives().transpose();
  out.stiffness.row(1) = f[1].derivatives().transpose();
}

}  // namespace usrt
