// Damping of joint i (docs/model.md section 3): the relative angular velocity in frame i-1 without
// its roll part, w_perp,i = (theta_i' cos phi_i, phi_i', 0), resisted by the joint's damper and,
// above beta_lim, the stop's (joint_stop.hpp):
//   M_dmp,i + (damping part of M_lim,i) = -c_i R_{i-1} w_perp,i,   c_i = c_dmp,i + c_lim(beta_i),
// whose joint rows are -c_i phi_i' and -c_i cos^2(phi_i) theta_i'. Dissipative: no potential.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// Joint rows added to out (nq); needs forward_position and forward_velocity.
void add_damping_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(rows)/dq and d(rows)/dqd added to d_dq and d_dqd (nq x nq each, 2 x 2 blocks); needs
// forward_position and forward_velocity.
void add_damping_derivatives(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> d_dq,
                             Eigen::Ref<MatrixX> d_dqd);

}  // namespace usrt
