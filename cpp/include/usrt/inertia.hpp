// Inertial loads (docs/model.md section 3, d'Alembert): for link j, I_j = R_j diag(I) R_j^T about
// its COM, F_j = -m_j c_j'', N_j = -(I_j alpha_j + omega_j x I_j omega_j), and
// M_inr,i = sum_{j >= i} (N_j + (c_j - o_i) x F_j), whose joint rows equal -(M(q) qdd + h(q, qd)).
//   Recursive Newton-Euler, O(n), for any qdd: the velocity pass (forward_velocity) and the
//   acceleration pass (forward_acceleration). Its backward sum ends in the tail's whole
//   d'Alembert wrench about o_1, which is the inertial part of the body wrench of docs/model.md
//   section 8 (body_wrench.hpp). The recursions start from the base's motion, TailData::base
//   (docs/model.md section 8: Omega, Omega' and A at o_1; zero for the still base), so every
//   velocity and acceleration here is absolute, in base axes.
//   Composite rigid bodies, O(n^2): the mass matrix M(q).
#pragma once

#include "usrt/model.hpp"

namespace usrt {

// data.omega from data.qd; run by forward_velocity (needs forward_kinematics).
void inertia_velocity_pass(const TailModel& model, TailData& data);

// data.alpha, acc_o, inertia, inertia_force and inertia_moment from data.qdd; run by
// forward_acceleration (needs forward_velocity).
void inertia_acceleration_pass(const TailModel& model, TailData& data);

// The inertia rows -(M qdd + h) added to out; needs forward_acceleration.
void add_inertia_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// M(q), nq x nq, kg m^2, symmetric positive definite; fills data.subtree_second and
// subtree_rot. Needs forward_kinematics.
void mass_matrix(const TailModel& model, TailData& data, Eigen::Ref<MatrixX> M);

// h(q, qd) at data.qd, N m: Coriolis and centrifugal terms. Runs forward_acceleration at
// qdd = 0 (the data is left there); needs forward_velocity.
void bias_forces(const TailModel& model, TailData& data, Eigen::Ref<VectorX> h);

// Kinetic energy 1/2 sum (m |c'|^2 + w^T I w) of the motion relative to the base (c', w
// seen from the base frame; all of it on a still base), J; needs forward_velocity.
double kinetic_energy(const TailModel& model, const TailData& data);

}  // namespace usrt
