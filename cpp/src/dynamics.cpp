#include "usrt/dynamics.hpp"

#include <Eigen/LU>
#include <array>
#include <stdexcept>

#include "usrt/cable_acceleration.hpp"
#include "usrt/cables.hpp"
#include "usrt/inertia.hpp"
#include "usrt/inertia_derivatives.hpp"
#include "usrt/joint_equations.hpp"
#include "usrt/loads.hpp"

namespace usrt {

DaeModel::DaeModel(const TailModel& model)
    : model_(model),
      data_(model),
      rows_(model.nq),
      K_(model.nq, model.nq),
      M_(model.nq, model.nq),
      J_(kCablesPerSegment * model.n_segments, model.nq),
      d_dq_(model.nq, model.nq),
      d_dv_(model.nq, model.nq),
      delta_(kCablesPerSegment, model.n_segments),
      rate_(kCablesPerSegment, model.n_segments),
      accel_(kCablesPerSegment, model.n_segments),
      displacements_(kCablesPerSegment, model.n_segments) {}

const MatrixX& DaeModel::displacements(const Eigen::Ref<const VectorX>& q, const std::vector<int>* wanted) {
  joint_trig(model_, data_, q);
  cable_displacements_from_trig(model_, data_, displacements_, wanted);
  return displacements_;
}

void DaeModel::residual(const CableTargets* targets, const std::vector<int>& taut, const VectorX& y,
                        const VectorX& yp, Eigen::Ref<VectorX> F) {
  const int nq = model_.nq, S = model_.n_segments;
  const auto q = y.head(nq), v = y.segment(nq, nq);
  const auto vdot = yp.segment(nq, nq);
  const Eigen::Map<const MatrixX> T(y.data() + 2 * nq, kCablesPerSegment, S);
  F.head(nq) = yp.head(nq) - v;
  joint_equations(model_, data_, q, v, vdot, T, rows_);  // leaves data_.sub at q
  F.segment(nq, nq) = rows_;
  const Parameters& p = model_.params;
  bool any_taut = false;
  for (int k = 0; k < S; ++k) any_taut |= taut[k] != 0;
  if (any_taut) taut_cable_motion(model_, data_, taut, v, vdot, delta_, rate_, accel_);  // data_.sub is at q
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = 2 * nq + kCablesPerSegment * k + j;
      F[r] = !(taut[k] >> j & 1) ? T(j, k)
                                 : targets->accel(j, k) - accel_(j, k) + p.kp * (targets->delta(j, k) - delta_(j, k)) +
                                       p.kv * (targets->rate(j, k) - rate_(j, k));
    }
}

void DaeModel::jacobian(const std::vector<int>& taut, const VectorX& y, const VectorX& yp, double cj,
                        Eigen::Ref<MatrixX> jac) {
  const int nq = model_.nq, n = model_.n, S = model_.n_segments, iv = nq, iT = 2 * nq;
  const VectorX q = y.head(nq), v = y.segment(nq, nq), vdot = yp.segment(nq, nq);
  const Eigen::Map<const MatrixX> T(y.data() + 2 * nq, kCablesPerSegment, S);
  const Parameters& p = model_.params;
  jac.setZero();
  jac.block(0, 0, nq, nq).diagonal().setConstant(cj);
  jac.block(0, iv, nq, nq).diagonal().setConstant(-1.0);

  // joint rows: statics (gravity, springs, stop, cable Hessians) ...
  static_forces(model_, data_, q, T, rows_, &K_);  // leaves data_.sub with derivatives at q
  jac.block(nq, 0, nq, nq) = K_;
  // ... damping, local to each joint ...
  for (int i = 1; i <= n; ++i) {
    const int a = model_.phi(i), b = model_.theta(i);
    const SubsegmentState& s = data_.sub[i];
    const bool stop = s.beta > p.beta_lim;
    const double c = p.c_dmp[i - 1] + (stop ? p.c1 * (s.beta - p.beta_lim) : 0.0);
    const double cph = data_.trig[i].cp, sph = data_.trig[i].sp;
    jac(nq + a, iv + a) -= c;
    jac(nq + b, iv + b) -= c * cph * cph;
    jac(nq + b, a) += 2.0 * c * cph * sph * v[b];
    if (stop) {  // c_lim = c1 (beta - beta_lim): d beta = (sp ct, cp st) / sin beta
      const double sb = std::sin(s.beta);
      const Vector2 dbeta(sph * data_.trig[i].ct / sb, cph * data_.trig[i].st / sb);
      for (int x = 0; x < 2; ++x) {
        const int col = x == 0 ? a : b;
        jac(nq + a, col) -= p.c1 * dbeta[x] * v[a];
        jac(nq + b, col) -= p.c1 * dbeta[x] * cph * cph * v[b];
      }
    }
  }
  // ... inertia, analytic (inertia_derivatives.hpp), and -cj M for v'
  compute_composites(model_, data_, true);
  mass_matrix(model_, data_, M_);
  inertia_row_derivatives(model_, data_, v, vdot, d_dq_, d_dv_);
  jac.block(nq, 0, nq, nq) += d_dq_;
  jac.block(nq, iv, nq, nq) += d_dv_ - cj * M_;
  // tension columns: -J^T
  cable_jacobian(model_, data_, J_);
  jac.block(nq, iT, nq, kCablesPerSegment * S) = -J_.transpose();

  // cable rows: F = delta_des'' - ell''-sums + Kp (delta_des - delta) + Kv (delta_des' - delta'),
  // each chord a 2 x 2 block (cable_acceleration.hpp), evaluated once for all cables through it
  std::array<Vector2, kCablesPerSegment> d_accel;
  for (int i = 1; i <= n; ++i) {
    const int through = chords_through(model_, i, &taut);
    if (through == 0) continue;
    const int a = model_.phi(i), b = model_.theta(i);
    const Vector2 vi(v[a], v[b]);
    chord_acceleration_gradients(model_.sub[i], data_.trig[i], v[a], v[b], vdot[a], vdot[b], d_accel);
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!(through >> j & 1)) continue;
      const Vector2& g = data_.sub[i].dell[j];
      const Vector2 Hv = data_.sub[i].hell[j] * vi;  // d(J v)/dq, and half of d ell''/d(rates)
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
  last_jac_ = jac;
  last_cj_ = cj;
  d_dyp_.setZero(size(), size());
  d_dyp_.block(0, 0, nq, nq).diagonal().setOnes();
  d_dyp_.block(nq, iv, nq, nq) = -M_;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) d_dyp_.row(iT + kCablesPerSegment * k + j).segment(iv, nq) = -J_.row(kCablesPerSegment * k + j);
}

void DaeModel::reform_jacobian(double cj, Eigen::Ref<MatrixX> jac) const {
  if (last_jac_.rows() != size()) throw std::logic_error("reform_jacobian: no jacobian() yet");
  jac = last_jac_ + (cj - last_cj_) * d_dyp_;
}

bool DaeModel::impact(const CableTargets& targets, const std::vector<int>& taut, const VectorX& q, VectorX& v,
                      MatrixX& impulse) {
  const int nq = model_.nq, S = model_.n_segments;
  std::vector<std::pair<int, int>> cables;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) cables.emplace_back(j, k);
  const int nt = static_cast<int>(cables.size());
  impulse = MatrixX::Zero(kCablesPerSegment, S);
  if (nt == 0) return true;
  forward_kinematics(model_, data_, q);
  compute_composites(model_, data_, true);
  evaluate_subsegments(model_, data_, false);
  mass_matrix(model_, data_, M_);
  cable_jacobian(model_, data_, J_);
  MatrixX A = MatrixX::Zero(nq + nt, nq + nt);
  VectorX rhs = VectorX::Zero(nq + nt);
  A.topLeftCorner(nq, nq) = M_;
  for (int c = 0; c < nt; ++c) {
    const auto [j, k] = cables[c];
    const int row = kCablesPerSegment * k + j;
    A.block(0, nq + c, nq, 1) = J_.row(row).transpose();
    A.block(nq + c, 0, 1, nq) = J_.row(row);
    rhs[nq + c] = targets.rate(j, k) - J_.row(row).dot(v);
  }
  Eigen::PartialPivLU<MatrixX> lu(A);
  const VectorX x = lu.solve(rhs);
  if (!x.allFinite() || lu.rcond() < 1e-14) return false;
  v += x.head(nq);
  for (int c = 0; c < nt; ++c) impulse(cables[c].first, cables[c].second) = x[nq + c];
  return true;
}

bool DaeModel::consistent_rates(const CableTargets* targets, const std::vector<int>& taut, const VectorX& q,
                                const VectorX& v, VectorX& vdot, MatrixX& T) {
  const int nq = model_.nq, S = model_.n_segments;
  const Parameters& p = model_.params;
  std::vector<std::pair<int, int>> cables;  // taut (j, k)
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) cables.emplace_back(j, k);
  const int nt = static_cast<int>(cables.size());

  forward_kinematics(model_, data_, q);
  compute_composites(model_, data_, true);
  evaluate_subsegments(model_, data_, true);
  mass_matrix(model_, data_, M_);
  VectorX h(nq), Q = VectorX::Zero(nq);
  bias_forces(model_, data_, v, h);
  add_gravity_forces(model_, data_, Q);
  add_spring_forces(model_, data_, Q);
  add_damping_forces(model_, data_, q, v, Q);
  cable_jacobian(model_, data_, J_);
  VectorX jdqd(kCablesPerSegment * S);
  cable_jdot_qdot(model_, data_, v, jdqd);
  MatrixX delta(kCablesPerSegment, S);
  cable_displacements(model_, data_, delta);

  MatrixX A = MatrixX::Zero(nq + nt, nq + nt);
  VectorX rhs(nq + nt);
  A.topLeftCorner(nq, nq) = M_;
  rhs.head(nq) = Q - h;
  for (int c = 0; c < nt; ++c) {
    const auto [j, k] = cables[c];
    const int row = kCablesPerSegment * k + j;
    A.block(0, nq + c, nq, 1) = J_.row(row).transpose();
    A.block(nq + c, 0, 1, nq) = J_.row(row);
    rhs[nq + c] = targets->accel(j, k) - jdqd[row] + p.kp * (targets->delta(j, k) - delta(j, k)) +
                  p.kv * (targets->rate(j, k) - J_.row(row).dot(v));
  }
  Eigen::PartialPivLU<MatrixX> lu(A);
  const VectorX x = lu.solve(rhs);
  if (!x.allFinite() || lu.rcond() < 1e-14) return false;
  vdot = x.head(nq);
  T = MatrixX::Zero(kCablesPerSegment, S);
  for (int c = 0; c < nt; ++c) T(cables[c].first, cables[c].second) = x[nq + c];
  return true;
}

}  // namespace usrt
