// The index-reduced dynamic model (docs/model.md section 5) as a DAE F(t, y, y') = 0 in the
// y = (q, v, T) of tail_dae.hpp, with the displacement constraints as the tension rows. For
// each cable:
//   taut:  delta_des'' - delta'' + Kp (delta_des - delta) + Kv (delta_des' - delta') = 0,
//          delta'' = J v' + Jdot v (algebraic in T through the joint rows)
//   slack: T = 0.
// Keeping every tension in y fixes the size, so a switch between taut sets only changes
// which rows apply. The tail is carried (docs/model.md section 8) by a still or prescribed base
// -- its motion set with set_base before each evaluation -- or by a floating body, whose
// unknowns and rows follow the tensions (floating_body.hpp).
#pragma once

#include <optional>
#include <vector>

#include "usrt/floating_body.hpp"
#include "usrt/tail_dae.hpp"
#include "usrt/taut_sets.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

class DaeModel {
 public:
  explicit DaeModel(const TailModel& model);

  int size() const { return dae_.size() + (body_ ? FloatingBody::kStates : 0); }
  const TailModel& model() const { return model_; }

  // The prescribed base's motion at the time of the next evaluations (the still, level base
  // until set); ignored with a floating body.
  void set_base(const BaseState& base) { dae_.data().base = base; }
  // A floating body carrying the tail (null: none); its unknowns start at y[dae size].
  void set_body(const Body* body);
  const FloatingBody* body() const { return body_ ? &*body_ : nullptr; }
  // IDA's settings: the tensions and the body's acceleration algebraic.
  IdaSettings ida_settings(double rtol, double atol, long max_steps) const;

  // targets may be null only when every taut set is empty (passive). Allocates nothing.
  // Leaves data() at (q, v, v') with the base's motion.
  void residual(const CableTargets* targets, const TautSets& taut, const VectorX& y, const VectorX& yp,
                Eigen::Ref<VectorX> F);

  // dF/dy + cj dF/dy' (size x size), analytic; the targets depend on t only, so they do not enter
  void jacobian(const TautSets& taut, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac);

  // the last jacobian() for another cj: its dF/dy kept (a modified-Newton matrix, as IDA
  // itself keeps one over several steps), cj dF/dy' exact. Needs a jacobian() first.
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const;

  // The state made consistent with its differential part (q, v and the body's pose and
  // twist): the tensions (and the body's acceleration) in y, and y', from the block system
  // [M J_t^T; J_t 0] [v'; T_t] = [Q - h; stabilised cable accelerations] (with a floating
  // body, M and the unknowns extended by the base's acceleration; with cable friction, J_f^T
  // in the top right block, at the rates J v). False if singular.
  bool consistent_state(const CableTargets* targets, const TautSets& taut, VectorX& y, VectorX& yp);

  // Velocity after the taut cables snap to their commanded rates (a plastic impact of
  // inextensible cables): v+ = v + dv with [M J_t^T; J_t 0] [dv; impulse] = [0; delta_des' - J_t v]
  // (with a floating body, its twist jumps too). y's velocities are updated; impulse
  // (3 x n_segments, N s) >= 0 pulls. False if singular.
  bool impact(const CableTargets& targets, const TautSets& taut, VectorX& y, MatrixX& impulse);

  const TailData& data() const { return dae_.data(); }

 private:
  // the system's mass matrix in its velocities (v, and the base's with a body) at data()'s q,
  // and the cable Jacobian over them; needs forward_position and forward_velocity
  void system_matrices(MatrixX& M, MatrixX& J);
  // the floating body's twist in data()'s base, its accelerations zero
  void moving_body(const VectorX& y);
  // with cable friction, J_f (the chord tensions' joint rows) over the system's velocities at
  // the cable rates `rate`, its base columns zero (the cables' forces on the base are internal);
  // nullptr without. Needs forward_position.
  const MatrixX* friction_jacobian(const MatrixX& rate);

  const TailModel& model_;
  TailDae dae_;
  std::optional<FloatingBody> body_;
  BaseDerivatives base_derivatives_;
  MatrixX M_, J_, Jf_, M_system_, J_system_, Jf_system_;
  MatrixX delta_, rate_, accel_;  // the taut cables' motion at the last residual()
  MatrixX last_jac_, d_dyp_;      // the last jacobian() and its dF/dy'
  double last_cj_ = 0;
};

}  // namespace usrt
