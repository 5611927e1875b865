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

void DaeModel::residual(const CableTargets* targets, const TautSets& taut, const VectorX& y, const VectorX& yp,
                        Eigen::Ref<VectorX> F) {
  const int nq = model_.nq, S = model_.n_segments;
  const auto v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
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
}

void DaeModel::jacobian(const TautSets& taut, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac) {
  const int nq = model_.nq, n = model_.n, S = model_.n_segments, iv = nq, iT = 2 * nq;
  const auto v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
  const Parameters& p = model_.params;
  dae_.jacobian(y, yp, cj, jac);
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

  // kept for reform_jacobian: dF/dy' is I (q rows), -M (joint rows) and -J (taut cable rows)
  const MatrixX& M = dae_.mass_matrix();
  const MatrixX& J = dae_.cable_jacobian();
  last_jac_ = jac;
  last_cj_ = cj;
  d_dyp_.setZero(size(), size());
  d_dyp_.block(0, 0, nq, nq).diagonal().setOnes();
  d_dyp_.block(nq, iv, nq, nq) = -M;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) d_dyp_.row(iT + kCablesPerSegment * k + j).segment(iv, nq) = -J.row(kCablesPerSegment * k + j);
}

void DaeModel::reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const {
  if (last_jac_.rows() != size()) throw std::logic_error("reform_jacobian: no jacobian() yet");
  jac = last_jac_ + (cj - last_cj_) * d_dyp_;
}

bool DaeModel::impact(const CableTargets& targets, const TautSets& taut, const VectorX& q, VectorX& v,
                      MatrixX& impulse) {
  const int nq = model_.nq, S = model_.n_segments;
  const std::vector<int> rows = taut_rows(taut);
  impulse = MatrixX::Zero(kCablesPerSegment, S);
  if (rows.empty()) return true;
  TailData& data = dae_.data();
  forward_position(model_, data, q);
  mass_matrix(model_, data, M_);
  cable_jacobian(model_, data, J_);
  // with friction the impulse spreads over the chords as a tension does, the cables moving at
  // their commanded rates
  const bool friction = has_cable_friction(model_);
  if (friction) {
    forward_cable_friction(model_, data, targets.rate);
    friction_cable_jacobian(model_, data, Jf_);
  }
  VectorX bottom(rows.size());
  for (std::size_t c = 0; c < rows.size(); ++c)
    bottom[c] = targets.rate(rows[c] % kCablesPerSegment, rows[c] / kCablesPerSegment) - J_.row(rows[c]).dot(v);
  VectorX dv, lambda;
  if (!solve_constrained(M_, J_, rows, VectorX::Zero(nq), bottom, dv, lambda, friction ? &Jf_ : nullptr)) return false;
  v += dv;
  impulse = tensions_of(rows, lambda, S);
  return true;
}

bool DaeModel::consistent_rates(const CableTargets* targets, const TautSets& taut, const VectorX& q, const VectorX& v,
                                VectorX& vdot, MatrixX& T) {
  const int nq = model_.nq, S = model_.n_segments;
  const Parameters& p = model_.params;
  const std::vector<int> rows = taut_rows(taut);
  TailData& data = dae_.data();
  forward_position(model_, data, q, true);
  forward_velocity(model_, data, v);
  mass_matrix(model_, data, M_);
  VectorX Q = VectorX::Zero(nq), h(nq);
  add_gravity_forces(model_, data, Q);
  add_spring_and_stop_forces(model_, data, Q);
  add_damping_forces(model_, data, Q);
  cable_jacobian(model_, data, J_);
  VectorX jdqd(kCablesPerSegment * S);
  cable_jdot_qdot(model_, data, jdqd);
  MatrixX delta(kCablesPerSegment, S);
  cable_displacements(model_, data, delta);
  bias_forces(model_, data, h);

  VectorX bottom(rows.size());
  for (std::size_t c = 0; c < rows.size(); ++c) {
    const int row = rows[c], j = row % kCablesPerSegment, k = row / kCablesPerSegment;
    bottom[c] = targets->accel(j, k) - jdqd[row] + p.kp * (targets->delta(j, k) - delta(j, k)) +
                p.kv * (targets->rate(j, k) - J_.row(row).dot(v));
  }
  const bool friction = has_cable_friction(model_);
  if (friction) {
    MatrixX rate(kCablesPerSegment, S);
    cable_rates(model_, data, v, rate);
    forward_cable_friction(model_, data, rate);
    friction_cable_jacobian(model_, data, Jf_);
  }
  VectorX tensions;
  if (!solve_constrained(M_, J_, rows, Q - h, bottom, vdot, tensions, friction ? &Jf_ : nullptr)) return false;
  T = tensions_of(rows, tensions, S);
  return true;
}

}  // namespace usrt
