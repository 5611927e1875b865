// Exact derivatives of the inertia rows -(M(q) qdd + h(q, qd)) with respect to q and qd,
// for the DAE Jacobian. Spatial algebra in the world frame about the origin (Featherstone
// notation; the structure of Carpentier and Mansard's RNEA derivatives): coordinate r of
// the chain (phi_1, theta_1, phi_2, ...) is a revolute axis S_r = [u_r; o_r x u_r], and
//   V_r = sum_{s<=r} S_s qd_s,   A_r = sum_{s<=r} S_s qdd_s + (V_s x S_s) qd_s,
//   F_i = I_i A_i + V_i x* I_i V_i (body i sits after theta_i),  tau_r = S_r . sum_{i after r} F_i.
// Turning coordinate b rotates everything after it about S_b, so for r >= b
//   dS_r/dq_b  = S_b x S_r,                 dI_i/dq_b x = S_b x* (I_i x) - I_i (S_b x x),
//   dV_r/dq_b  = S_b x (V_r - V_{b-1}),     dA_r/dq_b = S_b x (A_r - A_{b-1}) - (S_b x V_{b-1}) x (V_r - V_{b-1}),
//   dV_r/dqd_b = S_b,                       dA_r/dqd_b = S_b x (V_r - 2 V_{b-1}).
// O(n^2); inertia_ad.hpp (tests) checks it against forward AutoDiff.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// d(rows)/dq and d(rows)/dqd, nq x nq each, overwritten. Needs forward_kinematics at q.
void inertia_row_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                             const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> d_dq, Eigen::Ref<MatrixX> d_dqd);

}  // namespace usrt
