// Second derivatives of the static rows (docs/model.md sections 3, 5) contracted with a multiplier:
// the curvature the Newton iteration of inverse statics needs (task_statics.hpp), whose
// Lagrangian holds lambda^T F(q, T). F is the static rows within the stops, where the stop's
// load is zero: gravity + extension springs + compression springs - J^T T. Then
//   H = d^2 (lambda^T F) / dq^2 at fixed T,
// the third derivatives of the potentials contracted with lambda:
// - gravity couples the chain. With V = -g . sum m_j c_j and X_s = sum_{j >= joint(s)} m_j (c_j - o_s),
//   d^3 V / dq_a dq_b dq_c = -g . u_a x (u_b x (u_c x X_c)) for a, b, c in chain order, so
//   H_ab = g . [P_a x (u_a x v_b) + u_a x ((P_b - P_a) x v_b) + u_a x (u_b x Y_b)]   (a not after b)
//   with v_b = u_b x X_b, P_a = sum_{c before a} lambda_c u_c, Y_b = sum_{c from b on} lambda_c u_c x X_c;
// - the springs and the chords are local to their joint (2 x 2 blocks): a chord or spring
//   length l = |h - Q p| has its derivatives from those of Q p (task_kinematics.hpp's rule in
//   frame i-1), and l^2 = v . v differentiated three times gives l_abc; the compression spring
//   uses AutoDiff of its AD2 form (AD3, subsegment.hpp).
#pragma once

#include <array>

#include "usrt/model.hpp"

namespace usrt {

// H added to out (nq x nq). lambda (nq), T (3 x n_segments, N). Needs forward_kinematics.
void add_static_curvature(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& lambda,
                          const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out);

// The bend angle of joint i and its derivatives in (phi_i, theta_i), for beta > 0: the stop's
// boundary beta = beta_lim as a constraint. Needs joint_trig.
struct BendDerivatives {
  double beta = 0;                    // rad
  Vector2 gradient = Vector2::Zero();  // d beta / d(phi_i, theta_i)
  Matrix2 hessian = Matrix2::Zero();
};
BendDerivatives bend_derivatives(const TailData& data, int i);

}  // namespace usrt
