// Subsegment i (between disk i-1 and disk i) seen from frame i-1 with origin at
// joint i. Everything internal to it -- the three cable chords, the extension spring,
// the compression spring and the stop -- depends on (phi_i, theta_i) alone, so its
// gradients and Hessians are 2x2 blocks. The evaluation is templated on the scalar
// so that Eigen's forward AutoDiff (two directions) yields exact second derivatives
// of the analytic first derivatives.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

namespace usrt {

using Vector2 = Eigen::Vector2d;
using Matrix2 = Eigen::Matrix2d;
using AD2 = Eigen::AutoDiffScalar<Eigen::Vector2d>;

struct SubsegmentGeometry {
  std::array<Eigen::Vector3d, 3> hole_lower;  // holes of disk i-1, frame i-1, from o_i
  std::array<Eigen::Vector3d, 3> hole_upper;  // holes of disk i, frame i, from o_i
  Eigen::Vector3d anchor_lower;               // extension-spring anchor a_i, frame i-1, from o_i
  Eigen::Vector3d anchor_upper;               // extension-spring anchor b_i, frame i, from o_i
  double k_ex = 0, l_spg0 = 0, f_spg0 = 0;
  double k_cp = 0, beta_lim = 0, k0 = 0;
};

// Conservative part, as plain doubles with the 2x2 derivative blocks.
struct SubsegmentState {
  std::array<double, 3> ell{};   // chord lengths of cables j = 1..3
  std::array<Vector2, 3> dell;   // d ell_j / d(phi_i, theta_i)
  std::array<Matrix2, 3> hell;   // d^2 ell_j / d(phi_i, theta_i)^2
  std::array<Eigen::Vector3d, 3> hole_rotated;  // Q p_j: disk i's holes in frame i-1, from o_i
  Vector2 force;                 // generalised force of both springs and the stop (= -grad V)
  Matrix2 stiffness;             // d force / d(phi_i, theta_i)
  double beta = 0;               // bend angle
  double spring_length = 0;      // extension-spring anchor distance L_i
  Vector2 spring_dlength;        // d L_i / d(phi_i, theta_i)
};

namespace detail {

inline double value_of(double x) { return x; }
inline double value_of(const AD2& x) { return x.value(); }

// beta and beta / sin(beta) from s2 = sin^2(beta) and c = cos(beta). The series of
// asin(s)/s is used where it equals the closed form to machine precision, so the ratio
// and its derivatives are smooth and defined at beta = 0; beta itself is exact there too.
template <class S>
struct Bend {
  S beta, ratio;
};
template <class S>
Bend<S> bend(const S& s2, const S& c) {
  using std::atan2;
  using std::sqrt;
  if (value_of(s2) < 1e-6 && value_of(c) > 0.0) {
    const S ratio = S(1.0) + s2 * (S(1.0 / 6.0) + s2 * (S(3.0 / 40.0) + s2 * S(5.0 / 112.0)));
    return {ratio * sqrt(s2), ratio};
  }
  const S s = sqrt(s2);
  const S beta = atan2(s, c);
  return {beta, beta / s};
}

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;

// |v| d|v(phi,theta)|/d(phi,theta) for a chord v = fixed - Q p: a rotation of p about the
// pitch axis e_y or the yaw axis Q e_x shortens it by axis . (Q p x v / |v|). The caller
// divides by |v| once.
template <class S>
Eigen::Matrix<S, 2, 1> chord_gradient(const Vec3<S>& qp, const Vec3<S>& v, const Vec3<S>& yaw_axis) {
  const Vec3<S> m = qp.cross(v);
  Eigen::Matrix<S, 2, 1> g;
  g << -m.y(), -yaw_axis.dot(m);
  return g;
}

template <class S>
struct Local {
  std::array<S, 3> ell;
  std::array<Eigen::Matrix<S, 2, 1>, 3> dell;
  std::array<Vec3<S>, 3> hole_rotated;
  Eigen::Matrix<S, 2, 1> force;
  double beta;
  S spring_length;
  Eigen::Matrix<S, 2, 1> spring_dlength;
};

// cp, sp, ct, st: cos and sin of phi_i and theta_i
template <class S>
Local<S> evaluate(const SubsegmentGeometry& g, const S& cp, const S& sp, const S& ct, const S& st) {
  using std::sqrt;
  // Q = RY(phi) RX(theta)
  Eigen::Matrix<S, 3, 3> Q;
  Q << cp, sp * st, sp * ct,
       S(0.0), ct, -st,
       -sp, cp * st, cp * ct;
  const Vec3<S> yaw_axis = Q.col(0);

  Local<S> out;
  for (int j = 0; j < 3; ++j) {
    const Vec3<S> hp = Q * g.hole_upper[j].cast<S>();
    const Vec3<S> u = g.hole_lower[j].cast<S>() - hp;
    out.hole_rotated[j] = hp;
    out.ell[j] = sqrt(u.squaredNorm());
    out.dell[j] = chord_gradient<S>(hp, u, yaw_axis) / out.ell[j];
  }

  // extension spring: V = k (L - L0)^2 / 2 + F0 L
  const Vec3<S> bp = Q * g.anchor_upper.cast<S>();
  const Vec3<S> s = g.anchor_lower.cast<S>() - bp;
  const S L = sqrt(s.squaredNorm());
  const S f_spring = S(g.k_ex) * (L - S(g.l_spg0)) + S(g.f_spg0);
  out.spring_length = L;
  out.spring_dlength = chord_gradient<S>(bp, s, yaw_axis) / L;
  out.force = -f_spring * out.spring_dlength;

  // compression spring: V = k_cp beta^2 / 2; sin(beta) grad(beta) = (sp ct, cp st)
  const S s2 = st * st + sp * sp * ct * ct;
  const S cb = cp * ct;
  Eigen::Matrix<S, 2, 1> sin_grad_beta;
  sin_grad_beta << sp * ct, cp * st;
  const Bend<S> b = bend(s2, cb);
  out.force -= S(g.k_cp) * b.ratio * sin_grad_beta;
  // joint stop: V = k0 (beta - beta_lim)^2 / 2 above beta_lim (beta is far from 0 there)
  out.beta = value_of(b.beta);
  if (out.beta > g.beta_lim) out.force -= S(g.k0) * (b.beta - S(g.beta_lim)) / sqrt(s2) * sin_grad_beta;
  return out;
}

}  // namespace detail

// cos and sin of a joint's two angles, shared by the chain and the subsegment passes
struct JointTrig {
  double cp = 1, sp = 0, ct = 1, st = 0;
};

// Q_i = RY(phi_i) RX(theta_i), the relative rotation of frame i in frame i-1 (MODEL.md section 1)
inline Eigen::Matrix3d joint_rotation(const JointTrig& t) {
  Eigen::Matrix3d Q;
  Q << t.cp, t.sp * t.st, t.sp * t.ct, 0.0, t.ct, -t.st, -t.sp, t.cp * t.st, t.cp * t.ct;
  return Q;
}

// Values only (residual evaluations).
inline void evaluate_subsegment(const SubsegmentGeometry& g, const JointTrig& t, SubsegmentState& st) {
  const detail::Local<double> l = detail::evaluate<double>(g, t.cp, t.sp, t.ct, t.st);
  for (int j = 0; j < 3; ++j) {
    st.ell[j] = l.ell[j];
    st.dell[j] = l.dell[j];
    st.hole_rotated[j] = l.hole_rotated[j];
  }
  st.force = l.force;
  st.beta = l.beta;
  st.spring_length = l.spring_length;
  st.spring_dlength = l.spring_dlength;
}

// Values with the 2x2 Hessian blocks (Jacobian evaluations).
inline void evaluate_subsegment_with_derivatives(const SubsegmentGeometry& g, const JointTrig& t,
                                                 SubsegmentState& st) {
  // seeded with d/dphi and d/dtheta of the four trig values
  const AD2 cp(t.cp, Vector2(-t.sp, 0.0)), sp(t.sp, Vector2(t.cp, 0.0));
  const AD2 ct(t.ct, Vector2(0.0, -t.st)), st_(t.st, Vector2(0.0, t.ct));
  const detail::Local<AD2> l = detail::evaluate<AD2>(g, cp, sp, ct, st_);
  for (int j = 0; j < 3; ++j) {
    st.ell[j] = l.ell[j].value();
    st.dell[j] << l.dell[j][0].value(), l.dell[j][1].value();
    for (int x = 0; x < 3; ++x) st.hole_rotated[j][x] = l.hole_rotated[j][x].value();
    st.hell[j].row(0) = l.dell[j][0].derivatives().transpose();
    st.hell[j].row(1) = l.dell[j][1].derivatives().transpose();
  }
  st.force << l.force[0].value(), l.force[1].value();
  st.stiffness.row(0) = l.force[0].derivatives().transpose();
  st.stiffness.row(1) = l.force[1].derivatives().transpose();
  st.beta = l.beta;
  st.spring_length = l.spring_length.value();
  st.spring_dlength << l.spring_dlength[0].value(), l.spring_dlength[1].value();
}

}  // namespace usrt
