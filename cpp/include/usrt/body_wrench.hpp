// The body wrench (docs/model.md section 8): the force F_b and moment M_b (about o_1, base axes)
// that the tail exerts on the body carrying it,
//   F_b = sum_j m_j (g_b - a_j),   M_b = sum_j [c_j x m_j (g_b - a_j) - (I_j alpha_j + omega_j x I_j omega_j)],
// with absolute accelerations and velocities. Gravity's part comes from the subtree sums of
// forward_kinematics, the inertial part is the d'Alembert wrench that the Newton-Euler pass
// of forward_acceleration sums on its way down (TailData::inertia_force, inertia_moment): no
// second kinematic pass. Cables, springs, damping and stops act between the tail and the
// body or between links, and cancel in the total.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

using Wrench = Eigen::Matrix<double, 6, 1>;  // [F_x, F_y, F_z, M_x, M_y, M_z], N and N m

// Statics: F_b = (sum m_j) g_b, M_b = sum_j c_j x m_j g_b. Needs forward_kinematics.
Wrench static_body_wrench(const TailModel& model, const TailData& data);

// Dynamics: the static part plus the d'Alembert wrench. Needs forward_acceleration.
Wrench body_wrench(const TailModel& model, const TailData& data);

}  // namespace usrt
