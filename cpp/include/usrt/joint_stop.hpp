// The joint stop of joint i (docs/model.md section 3), engaged when beta_i > beta_lim:
//   M_lim,i = -k_lim (beta_i - beta_lim) n_i / sin beta_i - c_lim R_{i-1} w_perp,i,
//   k_lim = k0,  c_lim = c1 (beta_i - beta_lim)  above beta_lim, both 0 below,
//   potential V = k0 (beta_i - beta_lim)^2 / 2 above beta_lim.
// Its elastic part is a local load like the springs; its damping part adds c_lim to the
// joint's damping coefficient, and the damping rows (damping.hpp) carry it.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// The elastic generalised force -k0 (beta - beta_lim) grad(beta) at the bend b (with AD2:
// its derivative too), into out. Run by forward_position.
template <class S>
USRT_INLINE void evaluate_joint_stop(const SubsegmentGeometry& g, const JointBend<S>& b, LocalLoad& USRT_RESTRICT out) {
  using std::sqrt;
  if (value_of(b.beta) > g.beta_lim) {
    // beta is far from 0 there: sin beta from its square
    store_force(Vec2<S>(-(S(g.k0) * (b.beta - S(g.beta_lim)) / sqrt(b.sin2) * b.sin_grad)), out);
  } else {
    out.force.setZero();
    out.stiffness.setZero();
  }
}

// c_lim(beta), N m s/rad: the stop's damping coefficient.
inline double stop_damping(const SubsegmentGeometry& g, double beta) {
  return beta > g.beta_lim ? g.c1 * (beta - g.beta_lim) : 0.0;
}

// d c_lim / d(phi_i, theta_i) = c1 grad(beta) above beta_lim, else 0.
inline Vector2 stop_damping_gradient(const SubsegmentGeometry& g, double beta, const JointTrig& t) {
  if (!(beta > g.beta_lim)) return Vector2::Zero();
  const double sb = std::sin(beta);
  const Vector2 dbeta(t.sp * t.ct / sb, t.cp * t.st / sb);
  return g.c1 * dbeta;
}

// Elastic joint rows added to out (nq); needs forward_position.
void add_joint_stop_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(elastic rows)/dq added to out (nq x nq, 2 x 2 blocks); needs forward_position with derivatives.
void add_joint_stop_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// J; needs forward_position.
double joint_stop_potential(const TailModel& model, const TailData& data);

}  // namespace usrt
