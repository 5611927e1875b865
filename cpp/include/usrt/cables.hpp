// The cables (docs/model.md sections 2-3): chords, displacements, their Jacobian and J-dot q-dot,
// and the cable loads. Cable j of segment k runs through subsegments 1..end_k; its chord in
// subsegment i is u_{i,j} = h_{i-1,j} - h_{i,j}, ell_{i,j} = |u_{i,j}|, and
//   delta_{j,k} = sum_{i <= end_k} (ell_{i,j} - L_H2H0),
//   M_cbl,i = sum_{k : end_k >= i} sum_j T_{i,j,k} (h_{i,j} - o_i) x u_{i,j} / ell_{i,j},
// with T_{i,j,k} the tension in that chord: the cable's T_{j,k} in every chord for the
// frictionless cables of section 3 (section 10's capstan friction changes it chord by chord).
// By virtual work the frictionless rows are -J^T T. A chord depends only on (phi_i, theta_i),
// so J is built from the subsegments' 2-vectors and J-dot q-dot from their 2 x 2 Hessians.
//
// Cable rows are ordered (cable j = 1..3 of segment 1, then segment 2, ...); T and delta are
// 3 x n_segments, [cable j, segment k].
#pragma once

#include <type_traits>
#include <vector>

#include "usrt/model.hpp"

namespace usrt {

// The three chords at the joint frame f (with AD2: their Hessians too), into out. Run by
// forward_position.
template <class S>
USRT_INLINE void evaluate_cable_chords(const SubsegmentGeometry& g, const JointFrame<S>& f, ChordState& USRT_RESTRICT out) {
  using std::sqrt;
  for (int j = 0; j < 3; ++j) {
    const Vec3<S> hp = f.Q * g.hole_upper[j].cast<S>();
    const Vec3<S> u = g.hole_lower[j].cast<S>() - hp;
    const S ell = sqrt(u.squaredNorm());
    const Vec2<S> dell = chord_gradient<S>(hp, u, f.yaw_axis) / ell;
    out.ell[j] = value_of(ell);
    out.dell[j] << value_of(dell[0]), value_of(dell[1]);
    for (int x = 0; x < 3; ++x) out.hole_rotated[j][x] = value_of(hp[x]);
    if constexpr (std::is_same_v<S, AD2>) {
      out.hell[j].row(0) = dell[0].derivatives().transpose();
      out.hell[j].row(1) = dell[1].derivatives().transpose();
    }
  }
}

// The chords of subsegment i (bit j: chord j) that a cable in `cables` (a mask per segment;
// null: every cable) runs through.
int chords_through(const TailModel& model, int i, const std::vector<int>* cables);

// delta (3 x n_segments, m); needs forward_position.
void cable_displacements(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta);

// J = d delta / d q, (3 n_segments) x nq, m/rad; needs forward_position.
void cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> J);

// Row r = 3k + j of J without forming J; needs forward_position.
void cable_jacobian_row(const TailModel& model, const TailData& data, int j, int k, Eigen::Ref<VectorX> row);

// (d J / dt) qd at data.qd, 3 n_segments, m/s^2; needs forward_position with derivatives and
// forward_velocity.
void cable_jdot_qdot(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out);

// Joint rows of chord tensions added to out (nq): chord_T (3 n_segments) x n, N, holds in
// row 3k + j and column i - 1 the tension of cable j of segment k in subsegment i (read
// only where the cable runs); needs forward_position.
void add_chord_tension_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& chord_T,
                              Eigen::Ref<VectorX> out);

// Joint rows of frictionless cables, -J^T T (T 3 x n_segments, N), added to out; needs
// forward_position.
void add_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                      Eigen::Ref<VectorX> out);

// d(-J^T T)/dq at fixed T added to out (nq x nq, 2 x 2 blocks: each chord's Hessian weighted
// by the tensions of the cables through it); needs forward_position with derivatives.
void add_cable_stiffness(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                         Eigen::Ref<MatrixX> out);

// delta, delta' = J qd and delta'' = J qdd + Jdot qd (each 3 x n_segments) straight from each
// joint's own motion (cable_acceleration.hpp); needs joint_trig at q only.
void cable_motion(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                  const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta, Eigen::Ref<MatrixX> rate,
                  Eigen::Ref<MatrixX> accel);

// The same for the cables whose bits are set in taut[k] (the other entries are left zero),
// from the chords of forward_position at q.
void taut_cable_motion(const TailModel& model, const TailData& data, const std::vector<int>& taut,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta,
                       Eigen::Ref<MatrixX> rate, Eigen::Ref<MatrixX> accel);

// delta alone from joint_trig; with `wanted` (a mask per segment) only those cables, the
// other entries left zero.
void cable_displacements_from_trig(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta,
                                   const std::vector<int>* wanted = nullptr);

}  // namespace usrt
