// Forward kinematics of the chain (docs/model.md sections 1-2): rotations, joint, disk and COM
// positions, joint axes, and the subtree sums of mass and first moment that gravity and the
// mass matrix read. The first stages of the pipeline (forward.hpp).
#pragma once

#include <Eigen/Core>

#include "usrt/model.hpp"

namespace usrt {

// Throws std::invalid_argument unless q has model.nq finite entries.
void check_configuration(const TailModel& model, const Eigen::Ref<const VectorX>& q, const char* name = "q");

// [angles] data.q and data.trig alone: each joint's cosines and sines (all a chord depends on).
void joint_trig(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q);

// [angles, kinematics] data.q, trig, R, o, d, c, rho, gam, subtree_mass, subtree_first.
void forward_kinematics(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q);

// Global position of cable hole j (0-based) of disk i (0..n); needs forward_kinematics.
Eigen::Vector3d hole_position(const TailModel& model, const TailData& data, int i, int j);

// Global extension-spring anchors of subsegment i (1..n); need forward_kinematics.
Eigen::Vector3d spring_anchor_lower(const TailModel& model, const TailData& data, int i);
Eigen::Vector3d spring_anchor_upper(const TailModel& model, const TailData& data, int i);

// Joint axis of generalised coordinate a (q index): rho_i for a pitch, gamma_i for a yaw.
inline const Eigen::Vector3d& joint_axis(const TailModel& model, const TailData& data, int a) {
  return a < model.n ? data.rho[a + 1] : data.gam[a - model.n + 1];
}
// Joint (1..n) that coordinate a belongs to.
inline int joint_of(const TailModel& model, int a) { return a < model.n ? a + 1 : a - model.n + 1; }
// Position of coordinate a along the chain (phi_1, theta_1, phi_2, ...): a lower rank is nearer the base.
inline int chain_rank(const TailModel& model, int a) { return a < model.n ? 2 * a : 2 * (a - model.n) + 1; }

}  // namespace usrt
