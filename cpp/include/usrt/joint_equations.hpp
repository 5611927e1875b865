// The 12 (2n) joint equations of MODEL.md section 3: for each joint the pitch and yaw
// projections of gravity + springs, damping and stop + cables + inertia = 0. This file
// runs the stages in order; each stage lives in its own file.
#pragma once

#include "usrt/kinematics.hpp"

namespace usrt {

// Residual of the joint equations (rows ordered like q). T is 3 x n_segments, N.
void joint_equations(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                     const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd,
                     const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out);

// Static rows (inertia and damping dropped): gravity + springs + stop - J^T T.
// Runs forward_kinematics, compute_composites and evaluate_subsegments (with
// derivatives when dforces_dq is not null, which then receives d rows / d q).
void static_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                   const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out, MatrixX* dforces_dq);

// Total energy: kinetic + gravity + spring + stop potential.
double total_energy(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                    const Eigen::Ref<const VectorX>& qd);

}  // namespace usrt
