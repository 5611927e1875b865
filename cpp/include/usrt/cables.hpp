// Cable displacements, their Jacobian and J-dot q-dot (MODEL.md section 2), and the
// cable loads. Chord i of a cable depends only on (phi_i, theta_i), so J is built from
// the subsegments' 2-vectors and J-dot q-dot from their 2x2 Hessians. All of these
// need evaluate_subsegments first (with derivatives for jdot_qdot).
//
// Cable rows are ordered (cable j = 1..3 of segment 1, then segment 2, ...); T and
// delta are 3 x n_segments, [cable j, segment k].
#pragma once

#include <vector>

#include "usrt/kinematics.hpp"

namespace usrt {

// delta_{j,k} = sum_{i <= end_k} (ell_{i,j} - L_H2H0); out is 3 x n_segments.
void cable_displacements(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta);

// J = d delta / d q, (3 n_segments) x nq.
void cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> J);

// Row r = 3k + j of J without forming J.
void cable_jacobian_row(const TailModel& model, const TailData& data, int j, int k, Eigen::Ref<VectorX> row);

// (d J / dt) qd, 3 n_segments; needs evaluate_subsegments with derivatives.
void cable_jdot_qdot(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                     Eigen::Ref<VectorX> out);

// The chords of subsegment i (bit j: chord j) that a cable in `cables` (a mask per
// segment; null: every cable) runs through.
int chords_through(const TailModel& model, int i, const std::vector<int>* cables);

// delta, delta' = J qd and delta'' = J qdd + Jdot qd (each 3 x n_segments) straight from
// each joint's own motion (chord_motion); needs data.trig only (joint_trig or
// forward_kinematics at q).
void cable_motion(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                  const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta, Eigen::Ref<MatrixX> rate,
                  Eigen::Ref<MatrixX> accel);

// The same for the cables whose bits are set in taut[k] (the other entries are left
// zero), from data.sub as evaluate_subsegments left it at q.
void taut_cable_motion(const TailModel& model, const TailData& data, const std::vector<int>& taut,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta,
                       Eigen::Ref<MatrixX> rate, Eigen::Ref<MatrixX> accel);

// delta alone from data.trig; with `wanted` (a mask per segment) only those cables, the
// other entries left zero.
void cable_displacements_from_trig(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta,
                                   const std::vector<int>* wanted = nullptr);

// Generalised cable forces -J^T T added to out (virtual work of tensions T, 3 x n_segments).
void add_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                      Eigen::Ref<VectorX> out);

}  // namespace usrt
