#include "usrt/dynamics.hpp"

#include <array>
#include <stdexcept>

#include "usrt/cable_acceleration.hpp"
#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/damping.hpp"
#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/inertia.hpp"
#include "usrt/inertia_derivatives.hpp"

namespace usrt {

namespace {
// rows 3k + j of the taut cables
std::vector<int> taut_rows(const TautSets& taut) {
  std::vector<int> rows;
  for (int k = 0; k < static_cast<int>(taut.size()); ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) rows.push_back(kCablesPerSegment * k + j);
  return rows;
}

MatrixX tensions_of(const std::vector<int>& rows, const VectorX& values, int n_segments) {
  MatrixX T = MatrixX::Zero(kCablesPerSegment, n_segments);
  for (std::size_t c = 0; c < rows.size(); ++c) T(rows[c] % kCablesPerSegment, rows[c] / kCablesPerSegment) = values[c];
  return T;
}
}  // namespace

DaeModel::DaeModel(const TailModel& model)
    : model_(model),
      dae_(model),
      M_(model.nq, model.nq),
      J_(kCablesPerSegment * model.n_segments, model.nq),
      Jf_(kCablesPerSegment * model.n_segments, model.nq),
      delta_(kCablesPerSegment, model.n_segments),
      rate_(kCablesPerSegment, model.n_segments),
      accel_(kCablesPerSegment, model.n_segments) {}

void DaeModel::set_body(const Body* body) {
  if (body == nullptr) {
    body_.reset();
    return;
  }
  body_.emplace(model_, *body, dae_.size());
  // sized here, so that the residual path allocates nothing
  base_derivatives_.rows_domega.resize(model_.nq, 3);
  last_jac_.resize(0, 0);
}

IdaSettings DaeModel::ida_settings(double rtol, double atol, long max_steps) const {
  IdaSettings s = tail_ida_settings(model_, rtol, atol, max_steps);
  s.size = size();
  s.algebraic = {{2 * model_.nq, dae_.size()}};
  if (body_) s.algebraic.push_back({body_->offset() + FloatingBody::kAcceleration, size()});
  return s;
}

void DaeModel::residual(const CableTargets* targets, const TautSets& taut, const VectorX& y, const VectorX& yp,
                        Eigen::Ref<VectorX> F) {
  const int nq = model_.nq, S = model_.n_segments;
  const auto v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
  if (body_) body_->set_base(y, yp, dae_.data().base);
  dae_.residual(y, yp, F);
  const Parameters& p = model_.params;
  bool any_taut = false;
  for (int k = 0; k < S; ++k) any_taut |= taut[k] != 0;
  if (any_taut) taut_cable_motion(model_, dae_.data(), taut, v, vdot, delta_, rate_, accel_);
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = 2 * nq + kCablesPerSegment * k + j;
      F[r] = !(taut[k] >> j & 1) ? y[r]
                                 : targets->accel(j, k) - accel_(j, k) + p.kp * (targets->delta(j, k) - delta_(j, k)) +
                                       p.kv * (targets->rate(j, k) - rate_(j, k));
    }
  if (body_) body_->residual(dae_.data(), y, yp, F);
}

void DaeModel::jacobian(const TautSets& taut, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac) {
  const int nq = model_.nq, n = model_.n, S = model_.n_segments, iv = nq, iT = 2 * nq;
  const auto v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
  const Parameters& p = model_.params;
  if (body_) body_->set_base(y, yp, dae_.data().base);
  dae_.jacobian(y, yp, cj, jac, body_ ? &base_derivatives_ : nullptr);
  const TailData& data = dae_.data();
  // cable rows: F = delta_des'' - ell''-sums + Kp (delta_des - delta) + Kv (delta_des' - delta'),
  // each chord a 2 x 2 block (cable_acceleration.hpp), evaluated once for all cables through it
  std::array<Vector2, kCablesPerSegment> d_accel;
  for (int i = 1; i <= n; ++i) {
    const int through = chords_through(model_, i, &taut);
    if (through == 0) continue;
    const int a = model_.phi(i), b = model_.theta(i);
    const Vector2 vi(v[a], v[b]);
    chord_acceleration_gradients(model_.sub[i], data.trig[i], v[a], v[b], vdot[a], vdot[b], d_accel);
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!(through >> j & 1)) continue;
      const Vector2& g = data.sub[i].chords.dell[j];
      const Vector2 Hv = data.sub[i].chords.hell[j] * vi;  // d(J v)/dq, and half of d ell''/d(rates)
      const Vector2 dq = d_accel[j] + p.kp * g + p.kv * Hv, dv = 2.0 * Hv + (p.kv + cj) * g;
      for (int k = 0; k < S; ++k) {
        if (model_.seg_end[k] < i || !(taut[k] >> j & 1)) continue;
        const int r = iT + kCablesPerSegment * k + j;
        jac(r, a) -= dq[0];
        jac(r, b) -= dq[1];
        jac(r, iv + a) -= dv[0];
        jac(r, iv + b) -= dv[1];
      }
    }
  }
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (!(taut[k] >> j & 1)) jac(iT + kCablesPerSegment * k + j, iT + kCablesPerSegment * k + j) = 1.0;

  // kept for reform_jacobian: dF/dy' is I (q rows), -M (joint rows) and -J (taut cable rows),
  // and the body's
  const MatrixX& M = dae_.mass_matrix();
  const MatrixX& J = dae_.cable_jacobian();
  d_dyp_.setZero(size(), size());
  d_dyp_.block(0, 0, nq, nq).diagonal().setOnes();
  d_dyp_.block(nq, iv, nq, nq) = -M;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) d_dyp_.row(iT + kCablesPerSegment * k + j).segment(iv, nq) = -J.row(kCablesPerSegment * k + j);
  if (body_) body_->jacobian(model_, base_derivatives_, y, cj, jac, d_dyp_);
  last_jac_ = jac;
  last_cj_ = cj;
}

void DaeModel::reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const {
  if (last_jac_.rows() != size()) throw std::logic_error("reform_jacobian: no jacobian() yet");
  jac = last_jac_ + (cj - last_cj_) * d_dyp_;
}

void DaeModel::moving_body(const VectorX& y) {
  BaseState& base = dae_.data().base;
  body_->set_base(y, y, base);
  base.angular_acceleration.setZero();
  base.acceleration.setZero();
}

void DaeModel::system_matrices(MatrixX& M, MatrixX& J) {
  TailData& data = dae_.data();
  mass_matrix(model_, data, M_);
  cable_jacobian(model_, data, J_);
  if (!body_) {
    M = M_;
    J = J_;
    return;
  }
  // the coupling of the joints and the base, and the composite inertia (inertia_derivatives.hpp)
  MatrixX d_dq(model_.nq, model_.nq), d_dqd(model_.nq, model_.nq);
  inertia_row_derivatives(model_, data, data.qd, VectorX::Zero(model_.nq), d_dq, d_dqd, &base_derivatives_);
  body_->mass_matrix(M_, base_derivatives_, M);
  J = MatrixX::Zero(J_.rows(), model_.nq + 6);
  J.leftCols(model_.nq) = J_;
}

const MatrixX* DaeModel::friction_jacobian(const MatrixX& rate) {
  if (!has_cable_friction(model_)) return nullptr;
  TailData& data = dae_.data();
  forward_cable_friction(model_, data, rate);
  friction_cable_jacobian(model_, data, Jf_);
  if (!body_) return &Jf_;
  Jf_system_ = MatrixX::Zero(Jf_.rows(), model_.nq + 6);
  Jf_system_.leftCols(model_.nq) = Jf_;
  return &Jf_system_;
}

bool DaeModel::impact(const CableTargets& targets, const TautSets& taut, VectorX& y, MatrixX& impulse) {
  const int nq = model_.nq, S = model_.n_segments;
  const std::vector<int> rows = taut_rows(taut);
  impulse = MatrixX::Zero(kCablesPerSegment, S);
  if (rows.empty()) return true;
  TailData& data = dae_.data();
  if (body_) moving_body(y);
  forward_position(model_, data, y.head(nq));
  forward_velocity(model_, data, y.segment(nq, nq));
  system_matrices(M_system_, J_system_);
  const Eigen::Index nv = M_system_.rows();
  // with friction the impulse spreads over the chords as a tension does, the cables moving at
  // their commanded rates
  const MatrixX* Jf = friction_jacobian(targets.rate);
  VectorX bottom(rows.size());
  for (std::size_t c = 0; c < rows.size(); ++c)
    bottom[c] = targets.rate(rows[c] % kCablesPerSegment, rows[c] / kCablesPerSegment) -
                J_system_.row(rows[c]).head(nq).dot(y.segment(nq, nq));
  VectorX dv, lambda;
  if (!solve_constrained(M_system_, J_system_, rows, VectorX::Zero(nv), bottom, dv, lambda, Jf)) return false;
  y.segment(nq, nq) += dv.head(nq);
  if (body_) {  // the base's twist [Omega; velocity of o_1] jumps with the tail's
    const int o = body_->offset();
    y.segment<3>(o + FloatingBody::kOmega) += dv.segment<3>(nq);
    y.segment<3>(o + FloatingBody::kVelocity) += body_->get(y).orientation * Eigen::Vector3d(dv.segment<3>(nq + 3));
  }
  impulse = tensions_of(rows, lambda, S);
  return true;
}

bool DaeModel::consistent_state(const CableTargets* targets, const TautSets& taut, VectorX& y, VectorX& yp) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S;
  const Parameters& p = model_.params;
  const std::vector<int> rows = taut_rows(taut);
  const auto q = y.head(nq), v = y.segment(nq, nq);
  TailData& data = dae_.data();
  if (body_) moving_body(y);  // the base's accelerations unknown: 0 in the bias
  forward_position(model_, data, q, true);
  forward_velocity(model_, data, v);
  VectorX Q = VectorX::Zero(nq), h(nq);
  add_gravity_forces(model_, data, Q);
  add_spring_and_stop_forces(model_, data, Q);
  add_damping_forces(model_, data, Q);
  VectorX jdqd(nc);
  cable_jdot_qdot(model_, data, jdqd);
  MatrixX delta(kCablesPerSegment, S);
  cable_displacements(model_, data, delta);
  bias_forces(model_, data, h);  // the prescribed base's motion included
  system_matrices(M_system_, J_system_);
  const Eigen::Index nv = M_system_.rows();
  VectorX top(nv);
  top.head(nq) = Q - h;
  if (body_) top.tail<6>() = -body_->bias(data);

  VectorX bottom(rows.size());
  for (std::size_t c = 0; c < rows.size(); ++c) {
    const int row = rows[c], j = row % kCablesPerSegment, k = row / kCablesPerSegment;
    bottom[c] = targets->accel(j, k) - jdqd[row] + p.kp * (targets->delta(j, k) - delta(j, k)) +
                p.kv * (targets->rate(j, k) - J_.row(row).dot(v));
  }
  const MatrixX* Jf = nullptr;
  if (has_cable_friction(model_)) {  // the chords' tensions at the cables' rates J v
    MatrixX rate(kCablesPerSegment, S);
    cable_rates(model_, data, v, rate);
    Jf = friction_jacobian(rate);
  }
  VectorX accel, tensions;
  if (!solve_constrained(M_system_, J_system_, rows, top, bottom, accel, tensions, Jf)) return false;
  y.segment(2 * nq, nc) = Eigen::Map<const VectorX>(tensions_of(rows, tensions, S).data(), nc);
  yp.setZero(size());
  yp.head(nq) = v;
  yp.segment(nq, nq) = accel.head(nq);
  if (body_) {
    const int o = body_->offset();
    y.segment<3>(o + FloatingBody::kAcceleration) = accel.tail<3>();
    yp.segment<3>(o + FloatingBody::kOmega) = accel.segment<3>(nq);
    body_->rates(y, yp);
  }
  return true;
}

}  // namespace usrt
