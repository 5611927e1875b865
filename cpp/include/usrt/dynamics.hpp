// The index-reduced dynamic model (MODEL.md section 5) as a DAE F(t, y, y') = 0, with
// y = (q, v, T): T holds all 3 n_segments tensions, [segment][cable]. For each cable:
//   taut:  delta_des'' - delta'' + Kp (delta_des - delta) + Kv (delta_des' - delta') = 0,
//          delta'' = J v' + Jdot v (algebraic in T through the joint rows)
//   slack: T = 0.
// The joint rows are the 2n joint equations with qdd = v'. Keeping every tension in y
// fixes the size, so a switch between taut sets only changes which rows apply.
#pragma once

#include <vector>

#include "usrt/kinematics.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

class DaeModel {
 public:
  explicit DaeModel(const TailModel& model);

  int size() const { return 2 * model_.nq + kCablesPerSegment * model_.n_segments; }
  const TailModel& model() const { return model_; }

  // targets may be null only when every taut set is empty (passive)
  void residual(const CableTargets* targets, const std::vector<int>& taut, const VectorX& y, const VectorX& yp,
                Eigen::Ref<VectorX> F);

  // dF/dy + cj dF/dy' (size x size), analytic;
  // the targets depend on t only, so they do not enter
  void jacobian(const std::vector<int>& taut, const VectorX& y, const VectorX& yp, double cj,
                Eigen::Ref<MatrixX> jac);

  // the last jacobian() for another cj: its dF/dy kept (a modified-Newton matrix, as IDA
  // itself keeps one over several steps), cj dF/dy' exact. Needs a jacobian() first.
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const;

  // v' and T (3 x n_segments) consistent with (q, v): the block system
  // [M J_t^T; J_t 0] [v'; T_t] = [Q - h; stabilised cable accelerations]. False if singular.
  bool consistent_rates(const CableTargets* targets, const std::vector<int>& taut, const VectorX& q, const VectorX& v,
                        VectorX& vdot, MatrixX& T);

  // Velocity after the taut cables snap to their commanded rates (a plastic impact of
  // inextensible cables): v+ = v + dv with [M J_t^T; J_t 0] [dv; impulse] = [0; delta_des' - J_t v].
  // impulse (3 x n_segments, N s) >= 0 pulls. False if singular.
  bool impact(const CableTargets& targets, const std::vector<int>& taut, const VectorX& q, VectorX& v,
              MatrixX& impulse);

  // delta(q), 3 x n_segments, valid until the next call; with `wanted` (a mask per
  // segment) only those cables, the others zero
  const MatrixX& displacements(const Eigen::Ref<const VectorX>& q, const std::vector<int>* wanted = nullptr);

  // the scratchpad: kinematics and subsegments (chords and their gradients) at the q of
  // the last residual(); displacements() leaves only data().trig at its q
  const TailData& data() const { return data_; }

 private:
  const TailModel& model_;
  TailData data_;
  VectorX rows_;
  MatrixX K_, M_, J_, d_dq_, d_dv_;
  MatrixX delta_, rate_, accel_;  // the cables' motion at the last residual()
  MatrixX displacements_;         // at the last displacements()
  MatrixX last_jac_, d_dyp_;      // the last jacobian() and its dF/dy'
  double last_cj_ = 0;
};

}  // namespace usrt
