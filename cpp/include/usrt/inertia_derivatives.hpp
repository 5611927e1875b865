// Exact derivatives of the inertia rows -(M(q) qdd + h(q, qd)) with respect to q and qd,
// for the DAE Jacobian. Spatial algebra in base axes about o_1 (spatial.hpp; Featherstone
// notation; the structure of Carpentier and Mansard's RNEA derivatives): coordinate r of
// the chain (phi_1, theta_1, phi_2, ...) is a revolute axis S_r = [u_r; o_r x u_r], and
//   V_r = sum_{s<=r} S_s qd_s,   A_r = sum_{s<=r} S_s qdd_s + (V_s x S_s) qd_s,
//   F_i = I_i A_i + V_i x* I_i V_i (body i sits after theta_i),  tau_r = S_r . sum_{i after r} F_i.
// Turning coordinate b rotates everything after it about S_b, so for r >= b
//   dS_r/dq_b  = S_b x S_r,                 dI_i/dq_b x = S_b x* (I_i x) - I_i (S_b x x),
//   dV_r/dq_b  = S_b x (V_r - V_{b-1}),     dA_r/dq_b = S_b x (A_r - A_{b-1}) - (S_b x V_{b-1}) x (V_r - V_{b-1}),
//   dV_r/dqd_b = S_b,                       dA_r/dqd_b = S_b x (V_r - 2 V_{b-1}).
// The chain starts from the base's motion (TailData::base): V_0 = [Omega; 0] (base axes, taken
// in the inertial frame that moves with o_1 at this instant) and A_0 = [Omega'; A], and the
// formulas hold from there unchanged. A floating base (floating_body.hpp) makes V_0 and A_0
// unknowns too: with d A_i / d V_0 x = x x (V_i - V_0),
//   d(sum_{i >= j} F_i)/dV_0 x = x x* P_IV - Psi x - Ic (x x V_0),   d(sum F_i)/dA_0 = Ic.
// O(n^2); inertia_ad.hpp (tests) checks it against forward AutoDiff.
#pragma once

#include "usrt/model.hpp"
#include "usrt/spatial.hpp"

namespace usrt {

// The derivatives a floating base needs: of the joint rows in the base's motion, and of the
// tail's total spatial force sum_i F_i = -[inertia_moment; inertia_force] (about o_1, base axes;
// the force the base must supply, less gravity) in everything.
struct BaseDerivatives {
  MatrixX rows_domega;   // nq x 3, d rows / d Omega
  MatrixX coupling;      // 6 x nq, column r: Ic_j S_r = d(sum F)/d qdd_r; d rows / d A_0 = -coupling^T
  MatrixX force_dq;      // 6 x nq, d(sum F)/dq
  MatrixX force_dqd;     // 6 x nq, d(sum F)/dqd
  MatrixX force_domega;  // 6 x 3, d(sum F)/d Omega
  spatial::Matrix6 inertia;  // the tail's composite spatial inertia about o_1: d(sum F)/d A_0
};

// d(rows)/dq and d(rows)/dqd, nq x nq each, overwritten; with base, its fields too. Needs
// forward_kinematics at q and data.base set.
void inertia_row_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                             const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> d_dq, Eigen::Ref<MatrixX> d_dqd,
                             BaseDerivatives* base = nullptr);

}  // namespace usrt
