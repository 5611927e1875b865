// The task quantities of inverse statics (docs/model.md section 9): the tip d_n (the last disk's
// centre) and the segment-end directions z_k = R_{end_k} e_z, with their Jacobians and their
// second derivatives contracted with a weight vector. Both follow from the chain's axes: a
// coordinate a turns everything beyond its joint about its axis u_a (rho_i or gamma_i)
// through o_i, so for a point p and a direction z beyond it
//   dp/dq_a = u_a x (p - o_a),   dz/dq_a = u_a x z,
//   d^2 p / dq_a dq_b = u_a x (u_b x (p - o_b)),  d^2 z / dq_a dq_b = u_a x (u_b x z)
// for a not after b along the chain (chain_rank), and zero for a coordinate past the body.
// Everything here needs forward_kinematics.
#pragma once

#include <Eigen/Core>

#include "usrt/model.hpp"

namespace usrt {

// d_n, m.
inline const Eigen::Vector3d& tip_position(const TailModel& model, const TailData& data) { return data.d[model.n]; }

// R_body e_z (body = 1..n): the axis of link `body`; z_k is segment_direction with body = seg_end[k].
inline Eigen::Vector3d body_direction(const TailData& data, int body) { return data.R[body].col(2); }

// D = d d_n / d q, 3 x nq, m/rad.
void tip_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> D);

// Z = d (R_body e_z) / d q, 3 x nq, 1/rad (zero columns past the body).
void direction_jacobian(const TailModel& model, const TailData& data, int body, Eigen::Ref<MatrixX> Z);

// sum_x w_x d^2 (d_n)_x / dq dq added to out (nq x nq, symmetric).
void add_tip_hessian(const TailModel& model, const TailData& data, const Eigen::Vector3d& w, Eigen::Ref<MatrixX> out);

// sum_x w_x d^2 (R_body e_z)_x / dq dq added to out (nq x nq, symmetric).
void add_direction_hessian(const TailModel& model, const TailData& data, int body, const Eigen::Vector3d& w,
                           Eigen::Ref<MatrixX> out);

}  // namespace usrt
