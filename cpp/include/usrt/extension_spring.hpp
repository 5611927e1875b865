// The extension spring of subsegment i (docs/model.md section 3): anchors a_i = d_{i-1} + R_{i-1} p1
// on disk i-1 and b_i = d_i + R_i p2 on disk i, s_i = a_i - b_i, L_i = |s_i|,
//   force on disk i   F_i = (k_ex,i (L_i - L_spg0) + F_spg0) s_i / L_i,  M_ex,i = (b_i - o_i) x F_i,
//   potential         V = k_ex,i (L_i - L_spg0)^2 / 2 + F_spg0 L_i,
// so its joint rows are the generalised force -dV/d(phi_i, theta_i) = -(k (L - L0) + F0) dL.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// The spring's length, its gradient and its generalised force at the joint frame f (with
// AD2: their derivatives too), into out. Run by forward_position.
template <class S>
USRT_INLINE void evaluate_extension_spring(const SubsegmentGeometry& g, const JointFrame<S>& f,
                                           ExtensionSpringState& USRT_RESTRICT out) {
  using std::sqrt;
  const Vec3<S> bp = f.Q * g.anchor_upper.cast<S>();
  const Vec3<S> s = g.anchor_lower.cast<S>() - bp;
  const S L = sqrt(s.squaredNorm());
  const S tension = S(g.k_ex) * (L - S(g.l_spg0)) + S(g.f_spg0);
  const Vec2<S> dlength = chord_gradient<S>(bp, s, f.yaw_axis) / L;
  out.length = value_of(L);
  out.dlength << value_of(dlength[0]), value_of(dlength[1]);
  store_force(Vec2<S>(-tension * dlength), out);
}

// Joint rows added to out (nq); needs forward_position.
void add_extension_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(rows)/dq added to out (nq x nq, 2 x 2 blocks); needs forward_position with derivatives.
void add_extension_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// J; needs forward_position.
double extension_spring_potential(const TailModel& model, const TailData& data);

}  // namespace usrt
