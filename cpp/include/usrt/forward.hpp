// The pipeline (MuJoCo's engine_forward): the stages in order, each recording itself in
// TailData::valid, and the joint equations (docs/model.md section 3) they make up:
//   forward_position      kinematics (kinematics.hpp), then every subsegment's chords (cables.hpp),
//                         extension spring, compression spring and stop (their own files);
//   forward_velocity      qd and the body angular velocities (inertia.hpp);
//   forward_acceleration  qdd and recursive Newton-Euler: the inertia rows and the tail's wrench.
// The loads then read the stages: gravity.hpp, extension_spring.hpp, compression_spring.hpp,
// joint_stop.hpp, damping.hpp, cables.hpp, inertia.hpp. For each joint i the rows are the
// pitch and yaw projections of gravity + springs, damping and stop + cables + inertia.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// [angles, kinematics, position] at q; with_derivatives adds the subsegments' 2 x 2 Hessians
// [derivatives] (forward AutoDiff).
void forward_position(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                      bool with_derivatives = false);

// [velocity] at qd; needs forward_kinematics.
void forward_velocity(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qd);

// [acceleration] at qdd; needs forward_velocity.
void forward_acceleration(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qdd);

// The extension-spring, compression-spring and stop rows added to out; needs forward_position.
void add_spring_and_stop_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// Their derivative in q added to out; needs forward_position with derivatives.
void add_spring_and_stop_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// Residual of the joint equations (rows ordered like q), N m. T is 3 x n_segments, N: the
// tie-off tensions, distributed over the chords at the cable rates J qd when the cables
// have friction (cable_friction.hpp). Runs the three stages (and [friction] without the
// motor's gains: forward_motor_gains adds them).
void joint_equations(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                     const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd,
                     const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out);

// The static rows (inertia and damping dropped): gravity + springs + stop - J^T T. Runs
// forward_position (with derivatives when dforces_dq is not null, which then receives
// d rows / d q at fixed T). With cable friction (cable_friction.hpp) the cables' rows use
// the chord tensions at the cable rates cable_rate (3 x n_segments; null: still cables), its
// [friction] without the motor's gains.
void static_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                   const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out, MatrixX* dforces_dq,
                   const MatrixX* cable_rate = nullptr);

// Potential energy, J: gravity, extension springs, compression springs, stops; needs forward_position.
double potential_energy(const TailModel& model, const TailData& data);

// Total energy, J: kinetic + potential. Runs forward_position and forward_velocity.
double total_energy(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                    const Eigen::Ref<const VectorX>& qd);

}  // namespace usrt
