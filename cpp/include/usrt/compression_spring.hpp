// The compression spring of joint i (docs/model.md section 3): with the bend angle beta_i and the
// bend axis n_i = R_{i-1} (e_z x Q_i e_z), |n_i| = sin beta_i (subsegment.hpp),
//   M_cp,i = -k_cp,i (beta_i / sin beta_i) n_i,   potential V = k_cp,i beta_i^2 / 2,
// so its joint rows are -k_cp beta grad(beta) = -k_cp (beta / sin beta) sin(beta) grad(beta),
// smooth through the straight pose (the series of beta / sin beta).
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// The generalised force at the bend b (with AD2: its derivative too), into out. Run by
// forward_position.
template <class S>
USRT_INLINE void evaluate_compression_spring(const SubsegmentGeometry& g, const JointBend<S>& b,
                                             LocalLoad& USRT_RESTRICT out) {
  store_force(Vec2<S>(-(S(g.k_cp) * b.ratio * b.sin_grad)), out);
}

// Joint rows added to out (nq); needs forward_position.
void add_compression_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(rows)/dq added to out (nq x nq, 2 x 2 blocks); needs forward_position with derivatives.
void add_compression_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// J; needs forward_position.
double compression_spring_potential(const TailModel& model, const TailData& data);

}  // namespace usrt
