// Gravity (docs/model.md sections 3, 8): M_grv,i = sum_{j >= i} (c_j - o_i) x m_j g_b, from the
// subtree sums of forward_kinematics, with g_b the base's (TailData::base; -g e_x for the
// level base); potential V = -sum_j m_j g_b . c_j (m_j g x_c,j on the level base).
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// g_b, m/s^2: gravity in the base frame, the one place the loads read it.
inline const Eigen::Vector3d& gravity_vector(const TailData& data) { return data.base.gravity; }

// Joint rows added to out (nq); needs forward_kinematics.
void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(rows)/dq (= minus the Hessian of the potential) added to out (nq x nq); needs forward_kinematics.
void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// That stiffness times v (nq) added to out (nq), in O(nq) without forming it; needs forward_kinematics.
void add_gravity_stiffness_product(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& v,
                                   Eigen::Ref<VectorX> out);

// J; needs forward_kinematics.
double gravity_potential(const TailModel& model, const TailData& data);

}  // namespace usrt
