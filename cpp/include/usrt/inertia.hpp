// Inertial loads (MODEL.md section 3, d'Alembert): the rows
// rho_i^T M_inr,i, gamma_i^T M_inr,i = -(M(q) qdd + h(q, qd)).
//   inertia_forces: recursive Newton-Euler, O(n), for any qdd.
//   mass_matrix:    composite-rigid-body algorithm, O(n^2).
// Both need forward_kinematics; mass_matrix needs compute_composites(with_inertia) too.
#pragma once

#include "usrt/kinematics.hpp"

namespace usrt {

// -(M qdd + h) added to out.
void add_inertia_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qd,
                        const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<VectorX> out);

// M(q), nq x nq, symmetric positive definite.
void mass_matrix(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> M);

// h(q, qd): Coriolis and centrifugal terms, = -(inertia rows at qdd = 0).
void bias_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qd,
                 Eigen::Ref<VectorX> h);

// Kinetic energy 1/2 sum (m |c'|^2 + w^T I w), from the body velocities of the recursion.
double kinetic_energy(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qd);

}  // namespace usrt
