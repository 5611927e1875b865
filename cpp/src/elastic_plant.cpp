#include "usrt/elastic_plant.hpp"

#include <Eigen/LU>
#include <cmath>

#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/inertia.hpp"

namespace usrt {

void PlantOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(stiffness)) throw std::invalid_argument("PlantOptions.stiffness: must be a finite value > 0 (N/m)");
  if (!(std::isfinite(damping) && damping >= 0.0))
    throw std::invalid_argument("PlantOptions.damping: must be a finite value >= 0 (N s/m)");
  if (!(std::isfinite(toe_tension) && toe_tension >= 0.0))
    throw std::invalid_argument("PlantOptions.toe_tension: must be a finite value >= 0 (N)");
  if (!positive(rtol)) throw std::invalid_argument("PlantOptions.rtol: must be a finite value > 0");
  if (!positive(atol)) throw std::invalid_argument("PlantOptions.atol: must be a finite value > 0");
  if (max_steps < 1) throw std::invalid_argument("PlantOptions.max_steps: must be >= 1");
}

ElasticCablePlant::ElasticCablePlant(const TailModel& model, PlantOptions options)
    : model_(model),
      options_(options),
      dae_(model),
      data_(model),
      u_(MatrixX::Zero(kCablesPerSegment, model.n_segments)),
      du_(u_),
      T_(u_),
      delta_(u_),
      J_(kCablesPerSegment * model.n_segments, model.nq) {
  options_.validate();
}

ElasticCablePlant::~ElasticCablePlant() = default;

void ElasticCablePlant::inputs(double t) {
  const Eigen::Index m = knots_.size();
  const int nc = kCablesPerSegment * model_.n_segments;
  const bool hermite = du_knots_.size() != 0;
  Eigen::Map<VectorX> u(u_.data(), nc), du(du_.data(), nc);
  if (m == 1 || t < knots_[0] || t > knots_[m - 1]) {
    // outside the knots: continued with the end's rate (IDA may ask a hair past t1)
    const Eigen::Index i = (m == 1 || t < knots_[0]) ? 0 : m - 1;
    const VectorX rate = hermite ? VectorX(du_knots_.row(i).transpose())
                                 : m == 1 ? VectorX::Zero(nc)
                                          : VectorX((u_knots_.row(i == 0 ? 1 : m - 1) - u_knots_.row(i == 0 ? 0 : m - 2))
                                                        .transpose() /
                                                    (knots_[i == 0 ? 1 : m - 1] - knots_[i == 0 ? 0 : m - 2]));
    u = u_knots_.row(i).transpose() + (t - knots_[i]) * rate;
    du = rate;
    return;
  }
  if (cursor_ >= m - 1 || knots_[cursor_] > t) cursor_ = 0;
  while (cursor_ < m - 2 && knots_[cursor_ + 1] < t) ++cursor_;
  const double t0 = knots_[cursor_], h = knots_[cursor_ + 1] - t0, s = (t - t0) / h;
  const auto a = u_knots_.row(cursor_).transpose(), b = u_knots_.row(cursor_ + 1).transpose();
  if (!hermite) {
    u = a + s * (b - a);
    du = (b - a) / h;
    return;
  }
  // cubic Hermite on (u, u') at both ends
  const auto da = du_knots_.row(cursor_).transpose(), db = du_knots_.row(cursor_ + 1).transpose();
  const double s2 = s * s, s3 = s2 * s;
  u = (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * h * da + (-2 * s3 + 3 * s2) * b + (s3 - s2) * h * db;
  du = ((6 * s2 - 6 * s) * a + (3 * s2 - 4 * s + 1) * h * da + (-6 * s2 + 6 * s) * b + (3 * s2 - 2 * s) * h * db) / h;
}

void ElasticCablePlant::elastic(const TailData& data, MatrixX& T, MatrixX* dT_dq, MatrixX* dT_dv) {
  const int nq = model_.nq, S = model_.n_segments;
  const double k = options_.stiffness, c = options_.damping, band = options_.toe_band();
  require(data, stage::position | stage::velocity, "ElasticCablePlant::elastic");
  if (dT_dq) require(data, stage::derivatives, "ElasticCablePlant::elastic");
  const VectorX& v = data.qd;
  cable_displacements(model_, data, delta_);
  cable_jacobian(model_, data, J_);
  if (dT_dq) dT_dq->setZero(kCablesPerSegment * S, nq);
  if (dT_dv) dT_dv->setZero(kCablesPerSegment * S, nq);
  for (int s = 0; s < S; ++s)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * s + j;
      const double e = delta_(j, s) - u_(j, s), de = J_.row(r).dot(v) - du_(j, s);
      // the toe: f(e) = e^2 / 2 band below band, e - band / 2 above; g = f'
      const bool toe = e < band;
      const double f = e <= 0.0 ? 0.0 : toe ? 0.5 * e * e / band : e - 0.5 * band;
      const double g = e <= 0.0 ? 0.0 : toe ? e / band : 1.0;
      const double tension = k * f + c * g * de;
      T(j, s) = tension > 0.0 ? tension : 0.0;
      if (T(j, s) == 0.0 || !dT_dq) continue;
      const double dT_de = k * g + (toe ? c * de / band : 0.0);
      dT_dq->row(r) = dT_de * J_.row(r);
      dT_dv->row(r) = c * g * J_.row(r);
      for (int i = 1; i <= model_.seg_end[s]; ++i) {  // c g d(J v)/dq, local to each joint
        const int a = model_.phi(i), b = model_.theta(i);
        const Vector2 Hv = data.sub[i].chords.hell[j] * Vector2(v[a], v[b]);
        (*dT_dq)(r, a) += c * g * Hv[0];
        (*dT_dq)(r, b) += c * g * Hv[1];
      }
    }
}

void ElasticCablePlant::residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) {
  const int nc = dae_.cables();
  inputs(t);
  dae_.residual(y, yp, F);  // leaves its data at (q, v, v')
  elastic(dae_.data(), T_, nullptr, nullptr);
  F.tail(nc) = y.tail(nc) - Eigen::Map<const VectorX>(T_.data(), nc);
}

void ElasticCablePlant::jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac) {
  const int nq = model_.nq, nc = dae_.cables();
  inputs(t);
  dae_.jacobian(y, yp, cj, jac);  // leaves its data at q with derivatives, and v
  jac.block(2 * nq, 2 * nq, nc, nc).diagonal().setOnes();
  elastic(dae_.data(), T_, &dT_dq_, &dT_dv_);
  jac.block(2 * nq, 0, nc, nq) -= dT_dq_;
  jac.block(2 * nq, nq, nc, nq) -= dT_dv_;
}

void ElasticCablePlant::reset(double t0, const VectorX& q0, const VectorX& v0, const MatrixX& u0) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S, n = dae_.size();
  if (q0.size() != nq || v0.size() != nq) throw std::invalid_argument("reset: q0 and v0 must have nq entries");
  if (u0.rows() != kCablesPerSegment || u0.cols() != S)
    throw std::invalid_argument("reset: u0 must be 3 x n_segments");
  if (!q0.allFinite() || !v0.allFinite() || !u0.allFinite() || !std::isfinite(t0))
    throw std::invalid_argument("reset: t0, q0, v0 and u0 must be finite");
  knots_ = VectorX::Constant(1, t0);
  u_knots_ = Eigen::Map<const MatrixX>(u0.data(), 1, nc);
  du_knots_.resize(0, 0);
  cursor_ = 0;
  inputs(t0);
  forward_position(model_, data_, q0);
  forward_velocity(model_, data_, v0);
  elastic(data_, T_, nullptr, nullptr);
  // consistent v': the joint rows are linear in v' (their v' block is -M)
  VectorX y(n), yp = VectorX::Zero(n), F(n);
  y << q0, v0, Eigen::Map<const VectorX>(T_.data(), nc);
  yp.head(nq) = v0;
  dae_.residual(y, yp, F);
  MatrixX M(nq, nq);
  mass_matrix(model_, data_, M);
  VectorX vdot, none;
  if (!solve_constrained(M, J_, {}, F.segment(nq, nq), VectorX(), vdot, none))
    throw std::runtime_error("reset: the mass matrix is singular");
  yp.segment(nq, nq) = vdot;

  ida_.reset();
  ida_ = std::make_unique<IdaIntegrator>(static_cast<DaeSystem&>(*this),
                                         tail_ida_settings(model_, options_.rtol, options_.atol, options_.max_steps), t0,
                                         y, yp);
  t_ = t0;
  stats_ = IntegratorStats{};
}

void ElasticCablePlant::advance(double t1, const VectorX& knots, const MatrixX& u, const MatrixX& du) {
  const int nc = kCablesPerSegment * model_.n_segments;
  if (ida_ == nullptr) throw std::logic_error("advance: reset() first");
  if (!(std::isfinite(t1) && t1 > t_))
    throw std::invalid_argument("advance: t1 = " + std::to_string(t1) + " must be after t = " + std::to_string(t_));
  if (knots.size() < 1 || u.rows() != knots.size() || u.cols() != nc)
    throw std::invalid_argument("advance: expected knots (m) and u (m x " + std::to_string(nc) + ")");
  for (Eigen::Index i = 1; i < knots.size(); ++i)
    if (!(knots[i] > knots[i - 1])) throw std::invalid_argument("advance: knots must increase");
  if (!(knots[0] <= t_ + 1e-12 && knots[knots.size() - 1] >= t1 - 1e-12))
    throw std::invalid_argument("advance: the knots must span [t, t1]");
  if (du.size() != 0 && (du.rows() != u.rows() || du.cols() != nc))
    throw std::invalid_argument("advance: du must have the shape of u");
  if (!u.allFinite() || !knots.allFinite() || !du.allFinite())
    throw std::invalid_argument("advance: knots, u and du must be finite");
  knots_ = knots;
  u_knots_ = u;
  du_knots_ = du;
  cursor_ = 0;
  ida_->set_stop_time(t1);
  try {
    ida_->advance(t1);
  } catch (const IdaError& e) {
    stats_ = ida_->stats();
    throw SimulationError(std::string("plant: ") + e.what(), e.t, e.flag, SimulationResult());
  }
  stats_ = ida_->stats();  // IDA's counters run from reset()
  t_ = t1;
}

VectorX ElasticCablePlant::q() const { return ida_->y().head(model_.nq); }

VectorX ElasticCablePlant::v() const { return ida_->y().segment(model_.nq, model_.nq); }

MatrixX ElasticCablePlant::tensions() const {
  return Eigen::Map<const MatrixX>(ida_->y().data() + 2 * model_.nq, kCablesPerSegment, model_.n_segments);
}

MatrixX ElasticCablePlant::motor_tensions() {
  MatrixX T = tensions();
  if (!has_cable_friction(model_)) return T;
  MatrixX out(kCablesPerSegment, model_.n_segments);
  motor_tensions_at(model_, data_, q(), v(), T, out);
  return out;
}

double ElasticCablePlant::elastic_energy() {
  const MatrixX e = elongations();
  const double k = options_.stiffness, b = options_.toe_band();
  double energy = 0.0;
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const double x = e.data()[i];
    if (x <= 0.0) continue;
    energy += x < b ? k * x * x * x / (6.0 * b) : k * (0.5 * (x - 0.5 * b) * (x - 0.5 * b) + b * b / 24.0);
  }
  return energy;
}

MatrixX ElasticCablePlant::elongations() {
  forward_position(model_, data_, q());
  cable_displacements(model_, data_, delta_);
  inputs(t_);
  return delta_ - u_;
}

}  // namespace usrt
