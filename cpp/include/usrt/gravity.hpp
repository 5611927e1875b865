// Gravity (docs/model.md section 3): M_grv,i = sum_{j >= i} (c_j - o_i) x m_j g_b with g_b = -g e_x
// for the still, level base, from the subtree sums of forward_kinematics;
// potential V = sum_j m_j g x_c,j (x_c the height of COM j).
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// g_b, m/s^2: gravity in the base frame (docs/model.md section 8 gives it for a tilted base).
inline Eigen::Vector3d gravity_vector(const TailModel& model) { return -model.params.g * Eigen::Vector3d::UnitX(); }

// Joint rows added to out (nq); needs forward_kinematics.
void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(rows)/dq (= minus the Hessian of the potential) added to out (nq x nq); needs forward_kinematics.
void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// J; needs forward_kinematics.
double gravity_potential(const TailModel& model, const TailData& data);

}  // namespace usrt
