// Extension-spring design (docs/model.md section 6).
#pragma once

#include <vector>

#include "usrt/kinematics.hpp"
#include "usrt/parameters.hpp"

namespace usrt {

// Zero-actuation stiffnesses: at q = 0, T = 0 every pitch row vanishes,
// rho_i^T M_ex,i = -rho_i^T M_grv,i (the yaw rows vanish by symmetry). Closed form,
// linear in k; the k_ex of params are ignored. Throws std::invalid_argument when the
// spring geometry makes a joint's stiffness undetermined.
std::vector<double> zero_actuation_stiffness(const Parameters& params);

// The simplified prescribed-configuration model: in each subsegment i the tensions of
// two cables A and B alone balance joint i against gravity and the springs,
//   [rho_i^T m_A  rho_i^T m_B; gamma_i^T m_A  gamma_i^T m_B] [T_A; T_B] = -[rho_i^T M; gamma_i^T M],
// M = M_grv,i + M_USDA,i, m_X the cable-X moment per unit tension. The extension spring
// is linear in its own stiffness, so each tension is affine in it: T = a + b k_ex,i.
enum class TensionRows {
  pitch_shared,  // pitch row only; cables A and B share the tension equally (T_A = T_B = T / 2)
  both           // pitch and yaw rows, cables A and B
};

struct PrescribedTensions {
  MatrixX a;  // configurations x (n or 2n): column i-1 (pitch_shared) or 2(i-1)+{0: A, 1: B} (both)
  MatrixX b;  // the same layout: d T / d k_ex,i
};

// configurations: rows of q (nq each). cable_a, cable_b: 0-based cable indices.
// Throws std::invalid_argument on a bad shape, and std::domain_error naming the
// configuration and joint where the cables cannot balance the joint (singular system).
PrescribedTensions prescribed_tensions(const TailModel& model, const Eigen::Ref<const MatrixX>& configurations,
                                       int cable_a, int cable_b, TensionRows rows);

}  // namespace usrt
