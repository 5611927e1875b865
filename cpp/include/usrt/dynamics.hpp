// The index-reduced dynamic model (docs/model.md section 5) as a DAE F(t, y, y') = 0 in the
// y = (q, v, T) of tail_dae.hpp, with the displacement constraints as the tension rows. For
// each cable:
//   taut:  delta_des'' - delta'' + Kp (delta_des - delta) + Kv (delta_des' - delta') = 0,
//          delta'' = J v' + Jdot v (algebraic in T through the joint rows)
//   slack: T = 0.
// Keeping every tension in y fixes the size, so a switch between taut sets only changes
// which rows apply.
#pragma once

#include <vector>

#include "usrt/tail_dae.hpp"
#include "usrt/taut_sets.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

class DaeModel {
 public:
  explicit DaeModel(const TailModel& model);

  int size() const { return dae_.size(); }
  const TailModel& model() const { return model_; }

  // targets may be null only when every taut set is empty (passive). Allocates nothing.
  void residual(const CableTargets* targets, const TautSets& taut, const VectorX& y, const VectorX& yp,
                Eigen::Ref<VectorX> F);

  // dF/dy + cj dF/dy' (size x size), analytic; the targets depend on t only, so they do not enter
  void jacobian(const TautSets& taut, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac);

  // the last jacobian() for another cj: its dF/dy kept (a modified-Newton matrix, as IDA
  // itself keeps one over several steps), cj dF/dy' exact. Needs a jacobian() first.
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const;

  // v' and T (3 x n_segments) consistent with (q, v): the block system
  // [M J_t^T; J_t 0] [v'; T_t] = [Q - h; stabilised cable accelerations] (J_f^T in the top
  // right block with cable friction, at the rates J v). False if singular.
  bool consistent_rates(const CableTargets* targets, const TautSets& taut, const VectorX& q, const VectorX& v,
                        VectorX& vdot, MatrixX& T);

  // Velocity after the taut cables snap to their commanded rates (a plastic impact of
  // inextensible cables): v+ = v + dv with [M J_t^T; J_t 0] [dv; impulse] = [0; delta_des' - J_t v].
  // impulse (3 x n_segments, N s) >= 0 pulls. False if singular.
  bool impact(const CableTargets& targets, const TautSets& taut, const VectorX& q, VectorX& v, MatrixX& impulse);

 private:
  const TailModel& model_;
  TailDae dae_;
  MatrixX M_, J_, Jf_;
  MatrixX delta_, rate_, accel_;  // the taut cables' motion at the last residual()
  MatrixX last_jac_, d_dyp_;      // the last jacobian() and its dF/dy'
  double last_cj_ = 0;
};

}  // namespace usrt
