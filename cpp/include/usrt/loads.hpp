// Generalised forces of gravity and of the joints' internal loads (extension and
// compression springs, damping, stop), MODEL.md section 3, projected on the joint axes
// (the rows rho_i^T M and gamma_i^T M of the joint equations).
#pragma once

#include "usrt/kinematics.hpp"

namespace usrt {

// Composite mass and first moment of bodies i..n (data.comp_mass, comp_first), and with
// with_inertia their second moment and rotational inertia (comp_second, comp_rot, for
// the mass matrix); needs forward_kinematics.
void compute_composites(const TailModel& model, TailData& data, bool with_inertia = false);

// Gravity rows added to out; needs compute_composites.
void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// d(gravity rows)/dq (= minus the Hessian of the gravity potential) added to out (nq x nq).
void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// Spring and stop rows (conservative) added to out; needs evaluate_subsegments.
void add_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// Joint and stop damping rows at velocity qd added to out; needs evaluate_subsegments.
void add_damping_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& q,
                        const Eigen::Ref<const VectorX>& qd, Eigen::Ref<VectorX> out);

// d(spring and stop rows)/dq added to out; needs evaluate_subsegments with derivatives.
void add_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out);

// Potential energy: gravity (m g x_c), extension springs, compression springs, stops;
// needs forward_kinematics and evaluate_subsegments.
double potential_energy(const TailModel& model, const TailData& data);

}  // namespace usrt
