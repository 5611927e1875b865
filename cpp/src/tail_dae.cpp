#include "usrt/tail_dae.hpp"

#include <Eigen/LU>

#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/damping.hpp"
#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/inertia.hpp"
#include "usrt/inertia_derivatives.hpp"

namespace usrt {

TailDae::TailDae(const TailModel& model)
    : model_(model),
      data_(model),
      rows_(model.nq),
      K_(model.nq, model.nq),
      M_(model.nq, model.nq),
      J_(kCablesPerSegment * model.n_segments, model.nq),
      Jf_(kCablesPerSegment * model.n_segments, model.nq),
      d_dq_(model.nq, model.nq),
      d_dv_(model.nq, model.nq) {}

void TailDae::residual(const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) {
  const int nq = model_.nq;
  const auto v = y.segment(nq, nq);
  const Eigen::Map<const MatrixX> T(y.data() + 2 * nq, kCablesPerSegment, model_.n_segments);
  F.head(nq) = yp.head(nq) - v;
  joint_equations(model_, data_, y.head(nq), v, yp.segment(nq, nq), T, rows_);
  F.segment(nq, nq) = rows_;
}

void TailDae::jacobian(const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac, BaseDerivatives* base) {
  const int nq = model_.nq, iv = nq, iT = 2 * nq;
  const auto q = y.head(nq), v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
  const Eigen::Map<const MatrixX> T(y.data() + 2 * nq, kCablesPerSegment, model_.n_segments);
  jac.setZero();
  jac.block(0, 0, nq, nq).diagonal().setConstant(cj);
  jac.block(0, iv, nq, nq).diagonal().setConstant(-1.0);

  forward_position(model_, data_, q, true);
  forward_velocity(model_, data_, v);
  const bool friction = has_cable_friction(model_);
  if (friction) {
    cable_rates(model_, data_, v, data_.friction.rate);
    forward_cable_friction(model_, data_, data_.friction.rate, true, false);  // no joint row needs the motor's gains
  }
  // joint rows: gravity, springs, stop and cables at fixed T ...
  K_.setZero();
  add_gravity_stiffness(model_, data_, K_);
  add_spring_and_stop_stiffness(model_, data_, K_);
  if (friction) add_friction_cable_stiffness(model_, data_, T, K_);
  else add_cable_stiffness(model_, data_, T, K_);
  jac.block(nq, 0, nq, nq) = K_;
  // ... damping, local to each joint ...
  add_damping_derivatives(model_, data_, jac.block(nq, 0, nq, nq), jac.block(nq, iv, nq, nq));
  // ... inertia, analytic (inertia_derivatives.hpp), and -cj M for v'
  usrt::mass_matrix(model_, data_, M_);
  inertia_row_derivatives(model_, data_, v, vdot, d_dq_, d_dv_, base);
  jac.block(nq, 0, nq, nq) += d_dq_;
  jac.block(nq, iv, nq, nq) += d_dv_ - cj * M_;
  // ... the friction's sliding directions at the rates J(q) v ...
  if (friction) add_friction_rate_derivatives(model_, data_, T, jac.block(nq, 0, nq, nq), jac.block(nq, iv, nq, nq));
  // tension columns: -J^T (-J_f^T with friction)
  usrt::cable_jacobian(model_, data_, J_);
  if (friction) friction_cable_jacobian(model_, data_, Jf_);
  jac.block(nq, iT, nq, cables()) = friction ? -Jf_.transpose() : -J_.transpose();
}

IdaSettings tail_ida_settings(const TailModel& model, double rtol, double atol, long max_steps) {
  IdaSettings s;
  s.size = 2 * model.nq + kCablesPerSegment * model.n_segments;
  s.algebraic = {{2 * model.nq, s.size}};
  s.kinematic = model.nq;
  s.rtol = rtol;
  s.atol = atol;
  s.max_steps = max_steps;
  return s;
}

bool solve_constrained(const MatrixX& M, const MatrixX& J, const std::vector<int>& rows, const VectorX& top,
                       const VectorX& bottom, VectorX& x, VectorX& lambda, const MatrixX* J_top) {
  const MatrixX& Jt = J_top != nullptr ? *J_top : J;
  const Eigen::Index nq = M.rows();
  const int nt = static_cast<int>(rows.size());
  MatrixX A = MatrixX::Zero(nq + nt, nq + nt);
  VectorX rhs(nq + nt);
  A.topLeftCorner(nq, nq) = M;
  rhs.head(nq) = top;
  for (int c = 0; c < nt; ++c) {
    A.block(0, nq + c, nq, 1) = Jt.row(rows[c]).transpose();
    A.block(nq + c, 0, 1, nq) = J.row(rows[c]);
    rhs[nq + c] = bottom[c];
  }
  Eigen::PartialPivLU<MatrixX> lu(A);
  const VectorX solution = lu.solve(rhs);
  if (!solution.allFinite() || lu.rcond() < 1e-14) return false;
  x = solution.head(nq);
  lambda = solution.tail(nt);
  return true;
}

}  // namespace usrt
