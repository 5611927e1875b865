#include "usrt/task_statics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "usrt/cables.hpp"
#include "usrt/compression_spring.hpp"
#include "usrt/extension_spring.hpp"
#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/static_curvature.hpp"
#include "usrt/task_kinematics.hpp"
#include "usrt/workspace.hpp"

namespace usrt {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int count_bits(int mask) {
  int n = 0;
  for (; mask; mask &= mask - 1) ++n;
  return n;
}

// h(c) = acos(c)^2 / 2, the squared angle psi between two unit vectors with cos psi = c, and its
// derivatives in c: h' = -psi / sin psi, h'' = (sin psi - psi cos psi) / sin^3 psi (series near 0)
struct AngleSquare {
  double psi, d1, d2;
};
AngleSquare angle_square(double c) {
  c = std::clamp(c, -1.0, 1.0);
  AngleSquare a;
  a.psi = std::acos(c);
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
  if (a.psi < 1e-4) {
    const double p2 = a.psi * a.psi;
    a.d1 = -(1.0 + p2 / 6.0);
    a.d2 = 1.0 / 3.0 + 2.0 / 15.0 * p2;
  } else {
    a.d1 = -a.psi / s;
    a.d2 = (s - a.psi * c) / (s * s * s);
  }
  return a;
}

// an orthonormal basis of the plane normal to the unit vector t
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& t) {
  Eigen::Index least;
  t.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d e1 = t.cross(Eigen::Vector3d::Unit(least)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = e1;
  B.col(1) = t.cross(e1);
  return B;
}

std::string format_residual(double r) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3e", r);
  return text;
}
}  // namespace

const char* to_string(TaskStatus s) {
  switch (s) {
    case TaskStatus::converged: return "converged";
    case TaskStatus::unreachable: return "unreachable";
    case TaskStatus::max_iterations: return "max_iterations";
    case TaskStatus::line_search_failed: return "line_search_failed";
    case TaskStatus::singular_jacobian: return "singular_jacobian";
    case TaskStatus::no_feasible_set: return "no_feasible_set";
  }
  return "unknown";
}

void TaskOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(tolerance)) throw std::invalid_argument("TaskOptions.tolerance: must be a finite value > 0");
  if (!positive(optimality_tolerance))
    throw std::invalid_argument("TaskOptions.optimality_tolerance: must be a finite value > 0");
  if (max_iterations < 1) throw std::invalid_argument("TaskOptions.max_iterations: must be >= 1");
  if (!positive(max_step)) throw std::invalid_argument("TaskOptions.max_step: must be a finite value > 0");
  if (!nonnegative(tension_tolerance))
    throw std::invalid_argument("TaskOptions.tension_tolerance: must be a finite value >= 0");
  if (!positive(stop_tolerance)) throw std::invalid_argument("TaskOptions.stop_tolerance: must be a finite value > 0");
  if (!positive(reach_tolerance)) throw std::invalid_argument("TaskOptions.reach_tolerance: must be a finite value > 0");
  if (max_working_sets < 1) throw std::invalid_argument("TaskOptions.max_working_sets: must be >= 1");
}

// One target and how it is posed: as equality rows (constrained) or in the least-squares sense.
struct TaskSolver::Problem {
  TaskKind kind = TaskKind::tip;
  bool constrained = true;
  int segments = 0;
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  MatrixX directions;                               // 3 x n_segments, unit
  std::vector<Eigen::Matrix<double, 3, 2>> basis;   // the tangent plane of each direction
  int task_rows() const { return constrained ? (kind == TaskKind::tip ? 3 : 2 * segments) : 0; }
  bool objective() const { return !(constrained && kind == TaskKind::directions); }
  bool effort() const { return constrained && kind == TaskKind::tip; }
};

// A point, its multipliers and its working set. T is full (3 x n_segments, 0 on slack
// cables), nu per joint (0 off the working set).
struct TaskSolver::State {
  VectorX q;
  MatrixX T;
  VectorX lambda, mu, nu;
  TautSets taut;
  int stops = 0;
  bool least_squares = false;  // the mode the point was solved in
  bool has_multipliers = false;
};

struct TaskSolver::Attempt {
  bool converged = false;
  TaskStatus status = TaskStatus::max_iterations;
  int iterations = 0;
};

TaskSolver::TaskSolver(const TailModel& model, TaskOptions options)
    : model_(model), options_(options), data_(model), statics_(model) {
  options_.validate();
  T_ = MatrixX::Zero(kCablesPerSegment, model.n_segments);
  K_ = MatrixX::Zero(model.nq, model.nq);
  D_ = MatrixX::Zero(3, model.nq);
  Z_ = MatrixX::Zero(3, model.nq);
  F_ = VectorX::Zero(model.nq);
  row_ = VectorX::Zero(model.nq);
  lambda_ = VectorX::Zero(model.nq);
  // reference sizes: the straight tail's weight moment about joint 1, the joint rotation a
  // compression spring gives it, the cable tension that makes it, the tip travel of that rotation
  double mass = 0.0, k_mean = 0.0;
  for (double m : model.params.mass) mass += m;
  for (double k : model.params.k_cp) k_mean += k / model.n;
  const double length = model.n * model.params.l_j2j;
  moment0_ = std::max(0.1, model.params.g * mass * length / 2);
  angle0_ = moment0_ / std::max(0.1, k_mean);
  tension0_ = moment0_ / model.params.r_hl;
  length0_ = angle0_ * length;
}

void TaskSolver::set_base(const BaseState& base) {
  statics_.set_base(base);  // refuses a base that moves
  if (base.gravity != data_.base.gravity) seeded_ = false;
  data_.base = base;
}

TaskSolver::Problem TaskSolver::problem(TaskKind kind, const Eigen::Ref<const MatrixX>& target, bool constrained) const {
  Problem pb;
  pb.kind = kind;
  pb.constrained = constrained;
  pb.segments = model_.n_segments;
  if (kind == TaskKind::tip) {
    pb.tip = target.col(0);
  } else {
    pb.directions = target;
    for (int k = 0; k < model_.n_segments; ++k) {
      pb.directions.col(k).normalize();
      pb.basis.push_back(tangent_basis(pb.directions.col(k)));
    }
  }
  return pb;
}

void TaskSolver::check_target(TaskKind kind, const Eigen::Ref<const MatrixX>& target) const {
  const int cols = kind == TaskKind::tip ? 1 : model_.n_segments;
  if (target.rows() != 3 || target.cols() != cols)
    throw std::invalid_argument(std::string(kind == TaskKind::tip ? "tip" : "directions") + ": expected shape (" +
                                (kind == TaskKind::tip ? "3" : std::to_string(cols) + ", 3") + ")");
  if (!target.allFinite())
    throw std::invalid_argument(std::string(kind == TaskKind::tip ? "tip" : "directions") + ": not finite");
  if (kind == TaskKind::directions)
    for (int k = 0; k < cols; ++k)
      if (!(target.col(k).norm() > 0.0))
        throw std::invalid_argument("directions[" + std::to_string(k) + "]: a zero vector has no direction");
}

bool TaskSolver::admissible(const Problem& pb, const TautSets& taut, int stops) const {
  for (int m : taut)
    if (taut_count(m) > 2) return false;
  const int nt = taut_cables(taut), ns = count_bits(stops);
  if (!pb.constrained) return nt >= ns;
  if (pb.kind == TaskKind::directions) return ns == 0 && all_pairs(taut);
  return nt >= 3 + ns;
}

void TaskSolver::pack(const Problem& pb, const State& st, VectorX& z) const {
  const int nq = model_.nq, nt = taut_cables(st.taut), ns = count_bits(st.stops), ne = pb.task_rows();
  const bool kkt = pb.objective();
  z.resize(kkt ? 2 * nq + nt + ne + ns : nq + nt);
  z.head(nq) = st.q;
  int r = nq;
  for (int k = 0; k < model_.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (st.taut[k] >> j & 1) z[r++] = st.T(j, k);
  if (!kkt) return;
  z.segment(r, nq) = st.lambda;
  r += nq;
  for (int e = 0; e < ne; ++e) z[r++] = e < st.mu.size() ? st.mu[e] : 0.0;
  for (int i = 0; i < model_.n; ++i)
    if (st.stops >> i & 1) z[r++] = st.nu[i];
}

void TaskSolver::unpack(const Problem& pb, State& st, const VectorX& z) const {
  const int nq = model_.nq, ne = pb.task_rows();
  st.q = z.head(nq);
  st.T.setZero(kCablesPerSegment, model_.n_segments);
  int r = nq;
  for (int k = 0; k < model_.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (st.taut[k] >> j & 1) st.T(j, k) = z[r++];
  st.nu.setZero(model_.n);
  if (!pb.objective()) {
    st.lambda.setZero(nq);
    st.mu.setZero(ne);
    return;
  }
  st.lambda = z.segment(r, nq);
  r += nq;
  st.mu = z.segment(r, ne);
  r += ne;
  for (int i = 0; i < model_.n; ++i)
    if (st.stops >> i & 1) st.nu[i] = z[r++];
  st.has_multipliers = true;
}

// The rows and (with_matrix) their Jacobian at z, into R_ and M_. With an objective:
// rows [dL/dq | dL/dT | F | e | beta_s - beta_lim], columns [q | T | lambda | mu | nu];
// without: rows [F | e], columns [q | T]. Returns the size.
int TaskSolver::evaluate(const Problem& pb, const State& st, const VectorX& z, bool with_matrix) {
  const int nq = model_.nq, S = model_.n_segments;
  const int nt = taut_cables(st.taut), ns = count_bits(st.stops), ne = pb.task_rows();
  const bool kkt = pb.objective();
  const int nx = nq + nt, N = kkt ? nx + nq + ne + ns : nx;
  const int rF = kkt ? nx : 0, rE = rF + nq, rS = rE + ne;  // first rows of F, e, the stops
  at_answer_ = false;
  const int cL = nx, cM = nx + nq, cN = nx + nq + ne;        // first columns of lambda, mu, nu
  const auto q = z.head(nq);
  if (kkt) lambda_ = z.segment(cL, nq);
  else lambda_.setZero();

  T_.setZero();
  for (int k = 0, r = nq; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (st.taut[k] >> j & 1) T_(j, k) = z[r++];
  // the static rows' stiffness: for the matrix, or for its product with the multipliers
  const bool stiffness = with_matrix || kkt;
  forward_position(model_, data_, q, stiffness);
  // the static rows within the stops and their derivative in q
  F_.setZero();
  add_gravity_forces(model_, data_, F_);
  add_extension_spring_forces(model_, data_, F_);
  add_compression_spring_forces(model_, data_, F_);
  add_cable_forces(model_, data_, T_, F_);
  if (stiffness) {
    // gravity's part is dense: formed for the matrix only (the product alone is O(nq), below)
    K_.setZero();
    if (with_matrix) add_gravity_stiffness(model_, data_, K_);
    add_extension_spring_stiffness(model_, data_, K_);
    add_compression_spring_stiffness(model_, data_, K_);
    add_cable_stiffness(model_, data_, T_, K_);
  }

  R_.setZero(N);
  if (with_matrix) M_.setZero(N, N);
  f_ = 0.5 * (pb.effort() ? 1.0 : least_squares_tension(pb)) * T_.squaredNorm();
  R_.segment(rF, nq) = F_;
  if (with_matrix) M_.block(rF, 0, nq, nq) = K_;
  if (kkt) {
    R_.head(nq).noalias() += K_.transpose() * lambda_;
    if (!with_matrix) add_gravity_stiffness_product(model_, data_, lambda_, R_.head(nq));
    if (with_matrix) {
      M_.block(0, cL, nq, nq) = K_.transpose();
      add_static_curvature(model_, data_, lambda_, T_, M_.topLeftCorner(nq, nq));
    }
  }
  // the taut cables: -J_t^T T in F, the tension effort, the cross terms -(d^2 delta_c) lambda
  const double regular = least_squares_tension(pb);
  for (int k = 0, c = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!(st.taut[k] >> j & 1)) continue;
      cable_jacobian_row(model_, data_, j, k, row_);
      if (with_matrix) M_.block(rF, nq + c, nq, 1) = -row_;
      if (kkt) {
        R_[nq + c] = (pb.effort() ? 1.0 : regular) * T_(j, k) - row_.dot(lambda_);
        if (with_matrix) {
          M_.block(nq + c, cL, 1, nq) = -row_.transpose();
          M_(nq + c, nq + c) = pb.effort() ? 1.0 : regular;
          for (int i = 1; i <= model_.seg_end[k]; ++i) {
            const int a = model_.phi(i), b = model_.theta(i);
            const Vector2 w = -(data_.sub[i].chords.hell[j] * Vector2(lambda_[a], lambda_[b]));
            M_(a, nq + c) = M_(nq + c, a) = w[0];
            M_(b, nq + c) = M_(nq + c, b) = w[1];
          }
        }
      }
      ++c;
    }

  // the target: as rows e (constrained) or as the objective (least squares)
  auto W = M_.topLeftCorner(nq, nq);
  if (pb.kind == TaskKind::tip) {
    tip_jacobian(model_, data_, D_);
    const Eigen::Vector3d r = tip_position(model_, data_) - pb.tip;
    if (pb.constrained) {
      const Eigen::Vector3d mu = z.segment<3>(cM);
      R_.segment<3>(rE) = r;
      R_.head(nq).noalias() += D_.transpose() * mu;
      if (with_matrix) {
        M_.block(rE, 0, 3, nq) = D_;
        M_.block(0, cM, nq, 3) = D_.transpose();
        add_tip_hessian(model_, data_, mu, W);
      }
    } else {
      f_ += 0.5 * r.squaredNorm();
      R_.head(nq).noalias() += D_.transpose() * r;
      if (with_matrix) {
        W += D_.transpose() * D_;
        add_tip_hessian(model_, data_, r, W);
      }
    }
  } else {
    for (int k = 0; k < S; ++k) {
      const int body = model_.seg_end[k];
      direction_jacobian(model_, data_, body, Z_);
      const Eigen::Vector3d zk = body_direction(data_, body), t = pb.directions.col(k);
      if (pb.constrained) {
        const Eigen::Matrix<double, 3, 2>& B = pb.basis[k];
        R_.segment<2>(rE + 2 * k) = B.transpose() * zk;
        if (with_matrix) M_.block(rE + 2 * k, 0, 2, nq) = B.transpose() * Z_;
      } else {
        const AngleSquare h = angle_square(t.dot(zk));
        const VectorX g = Z_.transpose() * t;
        f_ += 0.5 * h.psi * h.psi;
        R_.head(nq) += h.d1 * g;
        if (with_matrix) {
          W += h.d2 * g * g.transpose();
          add_direction_hessian(model_, data_, body, h.d1 * t, W);
        }
      }
    }
  }
  // the stops held: beta_i = beta_lim
  for (int i = 1, s = 0; i <= model_.n; ++i) {
    if (!(st.stops >> (i - 1) & 1)) continue;
    const BendDerivatives bend = bend_derivatives(data_, i);
    const int a = model_.phi(i), b = model_.theta(i);
    R_[rS + s] = bend.beta - model_.params.beta_lim;
    const double nu = z[cN + s];
    R_[a] += nu * bend.gradient[0];
    R_[b] += nu * bend.gradient[1];
    if (with_matrix) {
      M_(rS + s, a) = M_(a, cN + s) = bend.gradient[0];
      M_(rS + s, b) = M_(b, cN + s) = bend.gradient[1];
      M_(a, a) += nu * bend.hessian(0, 0);
      M_(a, b) += nu * bend.hessian(0, 1);
      M_(b, a) += nu * bend.hessian(1, 0);
      M_(b, b) += nu * bend.hessian(1, 1);
    }
    ++s;
  }
  return N;
}

void TaskSolver::pass_at(const VectorX& q, unsigned stages) {
  // the passes data_ holds, where they were made at q (on a path step, the last evaluation's)
  if ((data_.valid & stages) == stages && data_.q == q) return;
  if (stages & stage::position) forward_position(model_, data_, q);
  else if (stages & stage::kinematics) forward_kinematics(model_, data_, q);
  else joint_trig(model_, data_, q);
}

void TaskSolver::estimate_multipliers(const Problem& pb, State& st) {
  st.mu.setZero(pb.task_rows());
  st.lambda.setZero(model_.nq);
  st.nu.setZero(model_.n);
  st.has_multipliers = true;
  if (!pb.objective()) return;
  // least squares of the stationarity rows at the point: y = -(A A^T)^-1 A grad f
  VectorX z;
  pack(pb, st, z);
  const int N = evaluate(pb, st, z, true);
  const int nx = model_.nq + taut_cables(st.taut), m = N - nx;
  const MatrixX A = M_.block(nx, 0, m, nx);
  const VectorX y = -(A * A.transpose()).ldlt().solve(A * R_.head(nx));
  if (!y.allFinite()) return;
  z.tail(m) = y;
  unpack(pb, st, z);
}

double TaskSolver::objective_scale(const Problem& pb) const {
  if (pb.effort()) return tension0_ * tension0_;
  return pb.kind == TaskKind::tip ? length0_ * length0_ : angle0_ * angle0_;
}

void TaskSolver::row_scales(const Problem& pb, int nx, int N) {
  // each row's natural size (the merits weigh rows by it) and its tolerance
  const int nq = model_.nq, ne = pb.task_rows();
  const bool kkt = pb.objective();
  const int m = kkt ? N - nx : N, ns = m - nq - ne;
  const double f0 = objective_scale(pb);
  const double e0 = pb.kind == TaskKind::tip ? length0_ : angle0_;
  natural_.resize(N);
  tol_.resize(N);
  if (kkt) {
    natural_.segment(0, nq).setConstant(f0 / angle0_);
    natural_.segment(nq, nx - nq).setConstant(f0 / tension0_);
    tol_.head(nx) = options_.optimality_tolerance * natural_.head(nx);
  }
  natural_.tail(m).head(nq).setConstant(moment0_);
  natural_.tail(m).segment(nq, ne).setConstant(e0);
  natural_.tail(ns).setConstant(angle0_);
  tol_.tail(m).head(nq + ne).setConstant(options_.tolerance);
  tol_.tail(ns).setConstant(options_.stop_tolerance);
}

TaskSolver::Attempt TaskSolver::newton(const Problem& pb, State& st) {
  const int nq = model_.nq;
  VectorX z;
  pack(pb, st, z);
  const int N = evaluate(pb, st, z, true);
  const int nx = nq + taut_cables(st.taut);
  const bool kkt = pb.objective();
  const int m = kkt ? N - nx : N;  // constraint rows
  const double f0 = objective_scale(pb);
  row_scales(pb, nx, N);
  auto residual_merit = [&]() { return 0.5 * (R_.array() / natural_.array()).square().sum(); };
  // with an objective, the exact penalty f / f0 + rho sum |c_i| / natural_i
  double rho = 0.0;
  auto penalty_merit = [&]() { return f_ / f0 + rho * (R_.tail(m).array().abs() / natural_.tail(m).array()).sum(); };

  Attempt a;
  VectorX step(N), dx, y_new;
  for (a.iterations = 0;; ++a.iterations) {
    if (!R_.allFinite()) {
      a.status = TaskStatus::max_iterations;
      return a;
    }
    if ((R_.array().abs() / tol_.array()).maxCoeff() <= 1.0) {
      a.converged = true;
      a.status = TaskStatus::converged;
      unpack(pb, st, z);
      at_answer_ = true;  // R_ and M_ are the answer's
      return a;
    }
    if (a.iterations == options_.max_iterations) {
      a.status = TaskStatus::max_iterations;
      return a;
    }
    double slope = 0.0;  // of the penalty merit along the step
    if (kkt) {
      const VectorX y = z.tail(m);
      if (!sqp_step(nx, m, y, dx, y_new)) {
        a.status = TaskStatus::singular_jacobian;
        return a;
      }
      step.head(nx) = dx;
      step.tail(m) = y_new - y;
      rho = std::max(rho, 1.1 * (y_new.array().abs() * natural_.tail(m).array()).maxCoeff() / f0);
      const VectorX grad = R_.head(nx) - M_.block(nx, 0, m, nx).transpose() * y;
      slope = grad.dot(dx) / f0 - rho * (R_.tail(m).array().abs() / natural_.tail(m).array()).sum();
    } else {
      lu_.compute(M_);
      step = lu_.solve(-R_);
      if (!step.allFinite() || lu_.rcond() < 1e-16) {
        a.status = TaskStatus::singular_jacobian;
        return a;
      }
    }
    const double step_q = step.head(nq).lpNorm<Eigen::Infinity>();
    double alpha = step_q > options_.max_step ? options_.max_step / step_q : 1.0;
    const double residual0 = residual_merit(), penalty0 = kkt ? penalty_merit() : 0.0;
    bool accepted = false;
    for (int ls = 0; ls < 40 && !accepted; ++ls, alpha *= 0.5) {
      const VectorX z_try = z + alpha * step;
      evaluate(pb, st, z_try, true);
      if (!R_.allFinite()) continue;
      // a descent of the penalty merit; or, for a full step, of the residual (near the answer,
      // where the penalty can refuse the steps that converge: the Maratos effect)
      const bool descent = kkt && slope < 0.0 && penalty_merit() <= penalty0 + 1e-4 * alpha * slope;
      const bool closer = (!kkt || alpha == 1.0) && residual_merit() <= (kkt ? 0.5 : 1.0 - 2e-4 * alpha) * residual0;
      if (descent || closer) {
        z = z_try;
        accepted = true;
      }
    }
    if (!accepted) {
      a.status = TaskStatus::line_search_failed;
      return a;
    }
  }
}

bool TaskSolver::sqp_step(int nx, int m, const VectorX& y, VectorX& dx, VectorX& y_new) {
  // the null-space method: A^T = Q1 R; a step p_r = -Q1 R^-T c onto the linearised constraints,
  // then along the null space Z the Newton step of the reduced Hessian Z^T W Z with its
  // eigenvalues made positive (|lambda|, at least 1e-10 of the largest): a descent direction
  // where the objective is not convex along the constraints
  const auto W = M_.topLeftCorner(nx, nx);
  const auto A = M_.block(nx, 0, m, nx);
  if (m > nx) return false;
  qr_.compute(A.transpose());
  const MatrixX Q = qr_.householderQ();
  const MatrixX Rm = qr_.matrixQR().topLeftCorner(m, m).triangularView<Eigen::Upper>();
  const double largest = Rm.diagonal().cwiseAbs().maxCoeff();
  if (!(Rm.diagonal().cwiseAbs().minCoeff() > 1e-13 * largest)) return false;
  const VectorX c = R_.tail(m);
  const VectorX grad = R_.head(nx) - A.transpose() * y;
  dx = -Q.leftCols(m) * Rm.transpose().triangularView<Eigen::Lower>().solve(c);
  if (nx > m) {
    const MatrixX Z = Q.rightCols(nx - m);
    const Eigen::SelfAdjointEigenSolver<MatrixX> eig(Z.transpose() * W * Z);
    VectorX lambda = eig.eigenvalues().cwiseAbs();
    lambda = lambda.cwiseMax(1e-10 * std::max(lambda.maxCoeff(), 1e-300));
    const VectorX g = Z.transpose() * (grad + W * dx);
    dx -= Z * (eig.eigenvectors() * ((eig.eigenvectors().transpose() * g).array() / lambda.array()).matrix());
  }
  y_new = -Rm.triangularView<Eigen::Upper>().solve(Q.leftCols(m).transpose() * (grad + W * dx));
  return dx.allFinite() && y_new.allFinite();
}

bool TaskSolver::descend(const Problem& pb, State& st) {
  if (!pb.objective()) return false;
  VectorX z;
  pack(pb, st, z);
  const int N = at_answer_ ? static_cast<int>(R_.size()) : evaluate(pb, st, z, true);  // newton's last, if at st
  const int nq = model_.nq, nx = nq + taut_cables(st.taut), m = N - nx;
  if (nx <= m) return false;
  // the Hessian of the Lagrangian on the null space of the constraints' Jacobian
  const Eigen::HouseholderQR<MatrixX> qr(M_.block(nx, 0, m, nx).transpose());
  const MatrixX Q = qr.householderQ();
  const MatrixX Z = Q.rightCols(nx - m);
  const Eigen::SelfAdjointEigenSolver<MatrixX> eig(Z.transpose() * M_.topLeftCorner(nx, nx) * Z);
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  if (!(eig.eigenvalues()[0] < -1e-8 * largest)) return false;
  VectorX d = Z * eig.eigenvectors().col(0);
  const double dq = d.head(nq).lpNorm<Eigen::Infinity>();
  d *= dq > 1e-9 ? 0.02 / dq : 1.0 / d.tail(nx - nq).lpNorm<Eigen::Infinity>();
  z.head(nx) += d;
  unpack(pb, st, z);
  return true;
}

double TaskSolver::objective(const Problem& pb, const State& st) {
  const double regular = 0.5 * least_squares_tension(pb) * st.T.squaredNorm();
  if (pb.effort()) return 0.5 * st.T.squaredNorm();
  if (!pb.objective()) return 0.0;
  pass_at(st.q, stage::kinematics);
  if (pb.kind == TaskKind::tip) return 0.5 * (tip_position(model_, data_) - pb.tip).squaredNorm() + regular;
  double f = regular;
  for (int k = 0; k < model_.n_segments; ++k) {
    const double psi = angle_square(body_direction(data_, model_.seg_end[k]).dot(pb.directions.col(k))).psi;
    f += 0.5 * psi * psi;
  }
  return f;
}

double TaskSolver::least_squares_tension(const Problem& pb) const {
  // least squares: a small tension effort (relative 1e-4 of the residual's natural size) picks the
  // least-tensioned of shapes equally near, and changes the residual only at second order
  if (pb.constrained) return 0.0;
  return 1e-4 * objective_scale(pb) / (tension0_ * tension0_);
}

TaskSolver::Outcome TaskSolver::active_set(const Problem& pb, State& st, TaskResult& out) {
  const int n = model_.n, S = model_.n_segments;
  // A descent search over working sets. A working set's answer that breaks a bound (a pushing
  // cable, a joint past its stop) proposes the sets that mend it; one within the bounds is a
  // candidate, and if it improves on the best so far, the sets its multipliers point to (a stop
  // pulled inwards released, a slack cable the Lagrangian wants taut taken up, in a pair by
  // handing over from the less tensioned one) are tried from it.
  struct Entry {
    TautSets taut;
    int stops;
    State base;
  };
  std::vector<Entry> queue{{st.taut, st.stops, st}};
  std::vector<long> tried;
  bool have_best = false, stuck = false;
  State best;
  double best_f = std::numeric_limits<double>::infinity();
  TaskStatus failure = TaskStatus::no_feasible_set;
  const double f0 = objective_scale(pb);
  for (int attempts = 0; attempts < options_.max_working_sets && !queue.empty();) {
    Entry entry = std::move(queue.front());
    queue.erase(queue.begin());
    const long key = static_cast<long>(taut_set_index(entry.taut)) * (1L << n) + entry.stops;
    if (std::find(tried.begin(), tried.end(), key) != tried.end()) continue;
    tried.push_back(key);
    ++attempts;
    ++out.working_sets;
    State trial = std::move(entry.base);
    trial.taut = entry.taut;
    trial.stops = entry.stops;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (!(entry.taut[k] >> j & 1)) trial.T(j, k) = 0.0;
    for (int i = 0; i < n; ++i)
      if (!(entry.stops >> i & 1)) trial.nu[i] = 0.0;
    Attempt a = newton(pb, trial);
    out.iterations += a.iterations;
    // a stationary point that is not a minimum (a symmetric shape between two mirror-image
    // minima, a maximum of the effort along the family): leave it along its negative curvature
    for (int escape = 0; escape < 3 && a.converged; ++escape) {
      State away = trial;
      if (!descend(pb, away)) break;
      const Attempt b = newton(pb, away);
      out.iterations += b.iterations;
      if (!b.converged || objective(pb, away) >= objective(pb, trial)) break;
      trial = away;
    }
    if (!a.converged) {
      failure = a.status;
      continue;
    }

    // primal bounds: the most pushing cable, the joint furthest past its stop
    std::vector<Entry> next;
    bool violated = false;
    int pk = -1, pj = -1;
    double most = -options_.tension_tolerance;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if ((trial.taut[k] >> j & 1) && trial.T(j, k) < most) {
          most = trial.T(j, k);
          pk = k;
          pj = j;
        }
    if (pk >= 0) {
      violated = true;
      for (int mask : {release(trial.taut[pk], pj), trial.taut[pk] & ~(1 << pj)}) {
        TautSets t = trial.taut;
        t[pk] = mask;
        if (admissible(pb, t, trial.stops)) next.push_back({t, trial.stops, trial});
      }
    }
    pass_at(trial.q, stage::angles);
    int over = -1;
    double worst = model_.params.beta_lim + options_.stop_tolerance;
    for (int i = 1; i <= n; ++i) {
      if (trial.stops >> (i - 1) & 1) continue;
      const double beta = bend_derivatives(data_, i).beta;
      if (beta > worst) {
        worst = beta;
        over = i;
      }
    }
    if (over > 0) {
      violated = true;
      const int stops = trial.stops | 1 << (over - 1);
      if (admissible(pb, trial.taut, stops)) next.push_back({trial.taut, stops, trial});
    }
    if (violated) {
      if (next.empty()) stuck = true;  // the bounds cannot hold the target with this freedom
      queue.insert(queue.begin(), next.begin(), next.end());
      continue;
    }

    // within the bounds: a candidate
    const double f = objective(pb, trial);
    if (have_best && f >= best_f - 1e-12 * f0) continue;
    have_best = true;
    best = trial;
    best_f = f;
    if (!pb.objective()) break;
    // the multipliers' signs, against the stationarity tolerance
    const double stop_tol = 10 * options_.optimality_tolerance * f0 / angle0_;
    const double cable_tol = 10 * options_.optimality_tolerance * f0 / tension0_;
    for (int i = 0; i < n; ++i)
      if ((trial.stops >> i & 1) && trial.nu[i] < -stop_tol) next.push_back({trial.taut, trial.stops & ~(1 << i), trial});
    pass_at(trial.q, stage::position);
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) {
        const int m = trial.taut[k];
        if (m >> j & 1) continue;
        cable_jacobian_row(model_, data_, j, k, row_);
        if (-row_.dot(trial.lambda) >= -cable_tol) continue;  // dL/dT_c at T_c = 0
        TautSets t = trial.taut;
        if (taut_count(m) < 2) {
          t[k] = m | 1 << j;
        } else {  // hand over from the less tensioned of the pair
          int weaker = -1;
          for (int c = 0; c < kCablesPerSegment; ++c)
            if ((m >> c & 1) && (weaker < 0 || trial.T(c, k) < trial.T(weaker, k))) weaker = c;
          t[k] = (m & ~(1 << weaker)) | 1 << j;
        }
        if (admissible(pb, t, trial.stops)) next.push_back({t, trial.stops, trial});
      }
    queue.insert(queue.begin(), next.begin(), next.end());
  }
  if (have_best) {
    st = best;
    return Outcome::solved;
  }
  out.status = failure;
  return stuck ? Outcome::infeasible : Outcome::failed;
}

void TaskSolver::task_quantity(TaskKind kind, const VectorX& q, MatrixX& out) {
  pass_at(q, stage::kinematics);
  if (kind == TaskKind::tip) {
    out = tip_position(model_, data_);
    return;
  }
  out.resize(3, model_.n_segments);
  for (int k = 0; k < model_.n_segments; ++k) out.col(k) = body_direction(data_, model_.seg_end[k]);
}

void TaskSolver::finish(const Problem& pb, const State& st, TaskResult& out) {
  const int S = model_.n_segments;
  out.q = st.q;
  out.T = st.T;
  out.taut = st.taut;
  out.stops.clear();
  for (int i = 0; i < model_.n; ++i)
    if (st.stops >> i & 1) out.stops.push_back(i + 1);
  pass_at(st.q, stage::position);
  out.delta.resize(kCablesPerSegment, S);
  cable_displacements(model_, data_, out.delta);
  task_quantity(pb.kind, st.q, out.achieved);
  out.residual = pb.kind == TaskKind::tip ? task_distance(pb.kind, out.achieved, pb.tip)
                                          : task_distance(pb.kind, out.achieved, pb.directions);
  out.effort = st.T.squaredNorm();
  out.converged = true;
  out.reachable = pb.constrained || out.residual <= options_.reach_tolerance;
  out.status = out.reachable ? TaskStatus::converged : TaskStatus::unreachable;
  out.message = out.reachable ? "converged"
                              : "out of reach: the nearest reachable " +
                                    std::string(pb.kind == TaskKind::tip ? "tip is " : "directions are ") +
                                    format_residual(out.residual) + (pb.kind == TaskKind::tip ? " m" : " rad") +
                                    " away";
}

bool TaskSolver::solve_step(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& st, TaskResult& out) {
  // a least-squares residual this small (the regularising tension effort keeps it from 0) is
  // probed with the target problem
  const double probe = 1e-2 * (kind == TaskKind::tip ? length0_ : angle0_);
  bool least_squares = st.least_squares, have_nearest = false;
  State from = st, nearest;
  for (int round = 0; round < 3; ++round) {
    const Problem pb = problem(kind, target, !least_squares);
    State trial = from;
    const bool changed = trial.least_squares != least_squares;
    trial.least_squares = least_squares;
    if (pb.constrained) {
      // a working set the target problem admits: two taut a segment where needed, no stops beyond its freedom
      for (int k = 0; k < model_.n_segments && !admissible(pb, trial.taut, trial.stops); ++k)
        for (int j = 0; j < kCablesPerSegment && taut_count(trial.taut[k]) < 2; ++j) trial.taut[k] |= 1 << j;
      while (!admissible(pb, trial.taut, trial.stops) && trial.stops) trial.stops &= trial.stops - 1;
      if (!admissible(pb, trial.taut, trial.stops)) trial.taut.assign(model_.n_segments, 0b110);
    }
    if (changed || !trial.has_multipliers || trial.mu.size() != pb.task_rows()) estimate_multipliers(pb, trial);
    const Outcome o = active_set(pb, trial, out);
    if (o == Outcome::solved) {
      finish(pb, trial, out);
      if (!pb.constrained && out.residual <= probe && round < 2) {
        nearest = trial;  // reachable, it seems: the target problem from here
        have_nearest = true;
        from = trial;
        least_squares = false;
        continue;
      }
      st = trial;
      return true;
    }
    if (pb.constrained) {
      if (have_nearest) {  // the target problem fails from the least-squares answer: that answer stands
        finish(problem(kind, target, false), nearest, out);
        st = nearest;
        return true;
      }
      from = o == Outcome::infeasible ? trial : st;  // the least-squares problem from the nearest point
      least_squares = true;
      continue;
    }
    break;
  }
  out.converged = false;
  if (out.status == TaskStatus::converged || out.status == TaskStatus::unreachable)
    out.status = TaskStatus::no_feasible_set;
  return false;
}

double TaskSolver::task_distance(TaskKind kind, const MatrixX& achieved, const Eigen::Ref<const MatrixX>& target) const {
  if (kind == TaskKind::tip) return (achieved.col(0) - target.col(0)).norm();
  double sum = 0.0;
  for (int k = 0; k < model_.n_segments; ++k) {
    // atan2(|z x t|, z . t): exact near 0, where acos loses half the digits
    const Eigen::Vector3d z = achieved.col(k), t = target.col(k).normalized();
    const double psi = std::atan2(z.cross(t).norm(), z.dot(t));
    sum += psi * psi;
  }
  return std::sqrt(sum);
}

bool TaskSolver::reach(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& st, TaskResult& out) {
  approach(kind, target, st, out);
  // then exactly: the target problem where the approach reached it, else the least-squares one
  const double probe = 1e-2 * (kind == TaskKind::tip ? length0_ : angle0_);
  MatrixX achieved;
  task_quantity(kind, st.q, achieved);
  st.least_squares = task_distance(kind, achieved, target) > probe;
  return solve_step(kind, target, st, out);
}

bool TaskSolver::approach(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& st, TaskResult& out) {
  // Levenberg-Marquardt in the taut cables' displacements u, every iterate a static shape of the
  // forward solver (which hands over between taut sets as it must): residual rows the task error
  // (tip d_n - p, or z_k - t_k), the stops' excess weighted, and a small tension effort; their
  // Jacobian through the static sensitivity [K -J_t^T; J_t 0] [dq; dT] = [0; du].
  const int nq = model_.nq, S = model_.n_segments, n = model_.n;
  const bool tip = kind == TaskKind::tip;
  const double e0 = tip ? length0_ : angle0_;
  const double w_stop = 10 * e0 / angle0_, w_tension = 1e-2 * e0 / tension0_;
  const int rows = (tip ? 3 : 3 * S) + n + kCablesPerSegment * S;
  MatrixX dir(3, S);
  if (!tip)
    for (int k = 0; k < S; ++k) dir.col(k) = target.col(k).normalized();
  VectorX r(rows), r_try(rows);
  MatrixX A;
  auto residual = [&](const VectorX& q, const MatrixX& T, VectorX& out_r) {
    forward_kinematics(model_, data_, q);
    int row = 0;
    if (tip) {
      out_r.head<3>() = tip_position(model_, data_) - target.col(0);
      row = 3;
    } else {
      for (int k = 0; k < S; ++k, row += 3) out_r.segment<3>(row) = body_direction(data_, model_.seg_end[k]) - dir.col(k);
    }
    for (int i = 1; i <= n; ++i, ++row) {
      const double beta = bend_derivatives(data_, i).beta;
      out_r[row] = w_stop * std::max(0.0, beta - model_.params.beta_lim);
    }
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) out_r[row++] = w_tension * T(j, k);
  };
  auto jacobian = [&](const State& x) {
    const int nt = taut_cables(x.taut);
    MatrixX& Sm = M_;
    Sm.setZero(nq + nt, nq + nt);
    static_forces(model_, data_, x.q, x.T, F_, &K_);
    Sm.topLeftCorner(nq, nq) = K_;
    for (int k = 0, c = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (x.taut[k] >> j & 1) {
          cable_jacobian_row(model_, data_, j, k, row_);
          Sm.block(0, nq + c, nq, 1) = -row_;
          Sm.block(nq + c, 0, 1, nq) = row_.transpose();
          ++c;
        }
    MatrixX rhs = MatrixX::Zero(nq + nt, nt);
    rhs.bottomRows(nt).setIdentity();
    lu_.compute(Sm);
    const MatrixX X = lu_.solve(rhs);  // [dq/du; dT/du]
    A.setZero(rows, nt);
    int row = 0;
    if (tip) {
      tip_jacobian(model_, data_, D_);
      A.topRows(3) = D_ * X.topRows(nq);
      row = 3;
    } else {
      for (int k = 0; k < S; ++k, row += 3) {
        direction_jacobian(model_, data_, model_.seg_end[k], Z_);
        A.middleRows(row, 3) = Z_ * X.topRows(nq);
      }
    }
    for (int i = 1; i <= n; ++i, ++row) {
      const BendDerivatives b = bend_derivatives(data_, i);
      if (b.beta > model_.params.beta_lim)
        A.row(row) = w_stop * (b.gradient[0] * X.row(model_.phi(i)) + b.gradient[1] * X.row(model_.theta(i)));
    }
    for (int k = 0, c = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j, ++row)
        if (x.taut[k] >> j & 1) A.row(row) = w_tension * X.row(nq + c++);
    return X.allFinite();
  };

  residual(st.q, st.T, r);
  double cost = r.squaredNorm(), mu = 1e-4;
  MatrixX delta(kCablesPerSegment, S);
  for (int it = 0; it < 100; ++it) {
    ++out.iterations;
    if (taut_cables(st.taut) == 0 || !jacobian(st)) break;
    const MatrixX H = A.transpose() * A;
    const VectorX g = A.transpose() * r;
    const double level = std::max(1e-300, H.trace() / H.rows());
    bool accepted = false;
    while (!accepted && mu < 1e8) {
      MatrixX Hm = H;
      Hm.diagonal().array() += mu * level;
      const VectorX du = Hm.ldlt().solve(-g);
      pass_at(st.q, stage::position);
      cable_displacements(model_, data_, delta);  // the followers paid out to the shape
      for (int k = 0, c = 0; k < S; ++k)
        for (int j = 0; j < kCablesPerSegment; ++j)
          if (st.taut[k] >> j & 1) delta(j, k) += du[c++];
      const StaticResult s = statics_.solve(delta, &st.q, &st.T, &st.taut);
      if (s.converged) {
        residual(s.q, s.T, r_try);
        const double c_try = r_try.squaredNorm();
        if (c_try < cost) {
          const bool done = cost - c_try <= 1e-12 * cost || du.lpNorm<Eigen::Infinity>() < 1e-13;
          st.q = s.q;
          st.T = s.T;
          st.taut = s.taut;
          r = r_try;
          cost = c_try;
          mu = std::max(mu / 3, 1e-10);
          accepted = true;
          if (done) it = 100;
          continue;
        }
      }
      mu *= 4;
    }
    if (!accepted) break;
  }
  st.has_multipliers = false;
  st.stops = 0;
  pass_at(st.q, stage::kinematics);
  return true;
}

TaskSolver::State TaskSolver::blank_state() const {
  const int S = model_.n_segments;
  State st;
  st.q = VectorX::Zero(model_.nq);
  st.T = MatrixX::Zero(kCablesPerSegment, S);
  st.lambda = VectorX::Zero(model_.nq);
  st.nu = VectorX::Zero(model_.n);
  st.taut.assign(S, 0b110);  // the upper pair: what holds a drooping tail up
  return st;
}

TaskSolver::State TaskSolver::start_state(const VectorX* q0) {
  const int S = model_.n_segments;
  State st = blank_state();
  if (q0 != nullptr) {
    forward_position(model_, data_, *q0);
    MatrixX delta(kCablesPerSegment, S);
    cable_displacements(model_, data_, delta);
    const StaticResult r = statics_.solve(delta, q0);
    if (r.converged) {
      st.q = r.q;
      st.T = r.T;
      st.taut = r.taut;
      return st;
    }
  }
  const StaticResult r = statics_.solve_unloaded();
  if (r.converged) st.q = r.q;
  return st;
}

MatrixX TaskSolver::target_derivative(const Problem& pb, const State& st, int N) {
  // d rows / d target at the point evaluate saw last
  const int nq = model_.nq, S = model_.n_segments;
  const int m = pb.kind == TaskKind::tip ? 3 : 3 * S;
  const int nt = taut_cables(st.taut), nx = nq + nt;
  const int rE = pb.objective() ? nx + nq : nq;
  MatrixX B = MatrixX::Zero(N, m);
  if (pb.kind == TaskKind::tip) {
    tip_jacobian(model_, data_, D_);
    if (pb.constrained) B.block(rE, 0, 3, 3) = -Eigen::Matrix3d::Identity();
    else B.topRows(nq) = -D_.transpose();
  } else {
    for (int k = 0; k < S; ++k) {
      const Eigen::Vector3d t = pb.directions.col(k);
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - t * t.transpose();  // a target's radial part is normalised away
      if (pb.constrained) {
        B.block(rE + 2 * k, 3 * k, 2, 3) = -pb.basis[k].transpose();
      } else {
        const int body = model_.seg_end[k];
        direction_jacobian(model_, data_, body, Z_);
        const Eigen::Vector3d zk = body_direction(data_, body);
        const AngleSquare h = angle_square(t.dot(zk));
        B.block(0, 3 * k, nq, 3) = (h.d2 * (Z_.transpose() * t) * zk.transpose() + h.d1 * Z_.transpose()) * P;
      }
    }
  }
  return B;
}

void TaskSolver::derivatives(const Problem& pb, const State& st, TaskResult& out) {
  const int nq = model_.nq, S = model_.n_segments;
  VectorX z;
  pack(pb, st, z);
  const int N = evaluate(pb, st, z, true);
  const int m = pb.kind == TaskKind::tip ? 3 : 3 * S;
  const MatrixX B = target_derivative(pb, st, N);
  lu_.compute(M_);
  const MatrixX dz = lu_.solve(-B);
  out.dq_dtarget = dz.topRows(nq);
  out.dT_dtarget = MatrixX::Zero(kCablesPerSegment * S, m);
  for (int k = 0, r = nq; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (st.taut[k] >> j & 1) out.dT_dtarget.row(kCablesPerSegment * k + j) = dz.row(r++);
  pass_at(st.q, stage::position);
  MatrixX J(kCablesPerSegment * S, nq);
  cable_jacobian(model_, data_, J);
  out.ddelta_dtarget = J * out.dq_dtarget;
}

namespace {
void fail(TaskResult& r, const TailModel& model, int columns, const std::string& what) {
  r.converged = false;
  r.reachable = false;
  r.q = VectorX::Constant(model.nq, kNaN);
  r.T = MatrixX::Constant(kCablesPerSegment, model.n_segments, kNaN);
  r.delta = MatrixX::Constant(kCablesPerSegment, model.n_segments, kNaN);
  r.achieved = MatrixX::Constant(3, columns, kNaN);
  r.residual = kNaN;
  r.effort = kNaN;
  r.taut.clear();
  r.stops.clear();
  r.dq_dtarget.resize(0, 0);
  r.ddelta_dtarget.resize(0, 0);
  r.dT_dtarget.resize(0, 0);
  r.message = what + " did not converge (" + to_string(r.status) + ") after " + std::to_string(r.iterations) +
              " iterations over " + std::to_string(r.working_sets) + " working sets";
}
}  // namespace

bool TaskSolver::solve_cold(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& st, TaskResult& out) {
  // The unloaded shape and the workspace samples nearest the target, each reached along a
  // path; the best answer stands (reachable before out of reach; then the least effort for a
  // tip, the least residual out of reach). The samples are drawn once per solver.
  if (!seeded_) {
    seeds_ = sample_workspace(model_, statics_, kSeedRays, kSeedPointsPerRay);
    seeded_ = true;
  }
  std::vector<std::pair<double, int>> near;
  MatrixX achieved;
  for (int i = 0; i < static_cast<int>(seeds_.size()); ++i)
    if (taut_cables(seeds_[i].taut) > 0) {
      task_quantity(kind, seeds_[i].q, achieved);
      near.emplace_back(task_distance(kind, achieved, target), i);
    }
  const int k = std::min<int>(kSeedStarts, static_cast<int>(near.size()));
  std::partial_sort(near.begin(), near.begin() + k, near.end());
  bool have = false;
  int spent = 0, sets = 0;
  for (int c = 0; c < k; ++c) {
    State trial = blank_state();
    const WorkspaceSample& w = seeds_[near[c].second];
    trial.q = w.q;
    trial.T = w.T;
    trial.taut = w.taut;
    TaskResult r;
    const bool ok = reach(kind, target, trial, r);
    spent += r.iterations;
    sets += r.working_sets;
    const bool better = ok && (!have || (r.reachable && !out.reachable) ||
                               (r.reachable == out.reachable &&
                                (r.reachable ? (kind == TaskKind::tip && r.effort < out.effort - 1e-9)
                                             : r.residual < out.residual - 1e-12)));
    if (better) {
      out = r;
      st = trial;
      have = true;
    } else if (!have) {
      out = r;
    }
    if (have && out.reachable && kind == TaskKind::directions) break;  // the shape of given directions
  }
  out.iterations = spent;
  out.working_sets = sets;
  return have;
}

TaskResult TaskSolver::solve(TaskKind kind, const Eigen::Ref<const MatrixX>& target, const VectorX* q0) {
  check_target(kind, target);
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  TaskResult out;
  State st;
  const bool ok = q0 != nullptr ? (st = start_state(q0), reach(kind, target, st, out))
                                : solve_cold(kind, target, st, out);
  if (!ok) {
    fail(out, model_, kind == TaskKind::tip ? 1 : model_.n_segments, "inverse statics");
    return out;
  }
  derivatives(problem(kind, target, !st.least_squares), st, out);
  return out;
}

void TaskSolver::prime_chord(const Problem& pb, const State& st) {
  // the KKT matrix of the answer factored, and the answer's tangent along the target
  chord_valid_ = false;
  if (!pb.constrained) return;
  pack(pb, st, packed_);
  factor_chord(pb, st, packed_);
}

void TaskSolver::factor_chord(const Problem& pb, const State& st, const VectorX& z) {
  // the KKT matrix at z (of the state, its working set) factored, with the tangent there
  const int N = evaluate(pb, st, z, true);
  const MatrixX B = target_derivative(pb, st, N);
  row_scales(pb, model_.nq + taut_cables(st.taut), N);
  chord_tol_ = tol_;
  chord_lu_.compute(M_);
  chord_tangent_ = chord_lu_.solve(-B);
  chord_valid_ = chord_tangent_.allFinite() && chord_lu_.rcond() > 1e-14;
  chord_kind_ = pb.kind;
  chord_taut_ = st.taut;
  chord_stops_ = st.stops;
}

bool TaskSolver::within_bounds(const Problem& pb, const State& st) {
  // what active_set asks of a candidate: no pushing cable, no joint past its stop, and with an
  // objective no multiplier asking to release a stop or take up a slack cable
  const int n = model_.n, S = model_.n_segments;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if ((st.taut[k] >> j & 1) && st.T(j, k) < -options_.tension_tolerance) return false;
  pass_at(st.q, stage::position);
  for (int i = 1; i <= n; ++i)
    if (!(st.stops >> (i - 1) & 1) && bend_derivatives(data_, i).beta > model_.params.beta_lim + options_.stop_tolerance)
      return false;
  if (!pb.objective()) return true;
  const double f0 = objective_scale(pb);
  const double stop_tol = 10 * options_.optimality_tolerance * f0 / angle0_;
  const double cable_tol = 10 * options_.optimality_tolerance * f0 / tension0_;
  for (int i = 0; i < n; ++i)
    if ((st.stops >> i & 1) && st.nu[i] < -stop_tol) return false;
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (st.taut[k] >> j & 1) continue;
      cable_jacobian_row(model_, data_, j, k, row_);
      if (-row_.dot(st.lambda) < -cable_tol) return false;
    }
  return true;
}

void TaskSolver::predict(const Eigen::Ref<const VectorX>& target, const Eigen::Ref<const VectorX>& previous, VectorX& z) {
  // Along a smooth path the last answers of this working set (three up to kPathPoints)
  // extrapolated in the targets' arc length (Lagrange), corrected along the tangent by where
  // the targets' own extrapolation misses: of the order of the answers used in the step. Else,
  // and where the targets turn a corner (their extrapolation further off than the step), the
  // tangent from the last answer.
  const double step = (target - previous).norm();
  const int m = path_count_;
  if (m >= 3 && path_z_[m - 1].size() == z.size() && step > 0) {
    double s[kPathPoints];  // the targets' arc length
    s[0] = 0.0;
    bool advancing = true;
    for (int i = 1; i < m; ++i) {
      s[i] = s[i - 1] + (path_p_[i] - path_p_[i - 1]).norm();
      advancing &= s[i] > s[i - 1];
    }
    if (advancing) {
      const double at = s[m - 1] + step;
      double w[kPathPoints];
      for (int i = 0; i < m; ++i) {
        w[i] = 1.0;
        for (int j = 0; j < m; ++j)
          if (j != i) w[i] *= (at - s[j]) / (s[i] - s[j]);
      }
      miss_ = target;
      for (int i = 0; i < m; ++i) miss_ -= w[i] * path_p_[i];
      if (miss_.norm() <= 0.5 * step) {
        z = w[0] * path_z_[0];
        for (int i = 1; i < m; ++i) z += w[i] * path_z_[i];
        z.noalias() += chord_tangent_ * miss_;
        return;
      }
    }
  }
  miss_ = target - previous;
  z.noalias() += chord_tangent_ * miss_;
}

void TaskSolver::remember(const Problem& pb, const State& st, const Eigen::Ref<const MatrixX>& target) {
  // the answers a path step extrapolates from: the last kPathPoints of one working set
  if (!pb.constrained || st.least_squares) {
    path_count_ = 0;
    return;
  }
  pack(pb, st, packed_);
  if (path_count_ > 0 &&
      (path_taut_ != st.taut || path_stops_ != st.stops || path_z_[path_count_ - 1].size() != packed_.size()))
    path_count_ = 0;
  if (path_count_ == kPathPoints) {
    for (int i = 1; i < kPathPoints; ++i) {
      std::swap(path_z_[i - 1], path_z_[i]);
      std::swap(path_p_[i - 1], path_p_[i]);
    }
    --path_count_;
  }
  std::swap(path_z_[path_count_], packed_);  // packed_ takes over the storage it replaces
  path_p_[path_count_] = Eigen::Map<const VectorX>(target.data(), target.size());
  ++path_count_;
  path_taut_ = st.taut;
  path_stops_ = st.stops;
}

bool TaskSolver::continue_step(TaskKind kind, const Eigen::Ref<const MatrixX>& target, const MatrixX& previous,
                               State& st, State& trial, TaskResult& out) {
  // A step along a path in the last answer's working set: the predictor, then chord
  // iterations on the KKT system with the matrix factored at an earlier answer (its rows and
  // their Jacobian are the target problem's, so the fixed point is the Newton answer). Where
  // the chord does not contract fourfold an iteration, the matrix has aged: it is factored
  // again at the iterate, once a step. False (nothing changed but the factorisation) where the
  // working set changes, a bound breaks, or the chord still does not contract: the full
  // active-set step takes over. trial: the candidate's storage, kept from step to step; on
  // success it and st trade places.
  if (!chord_valid_ || st.least_squares || !st.has_multipliers || chord_kind_ != kind || chord_taut_ != st.taut ||
      chord_stops_ != st.stops)
    return false;
  const Problem pb = problem(kind, target, true);
  if (pb.objective() && st.mu.size() != pb.task_rows()) return false;
  VectorX& z = chord_z_;
  pack(pb, st, z);
  if (z.size() != chord_tangent_.rows()) return false;
  const Eigen::Map<const VectorX> now(target.data(), target.size()), before(previous.data(), previous.size());
  predict(now, before, z);
  double last = std::numeric_limits<double>::infinity();
  bool refactored = false;
  for (int it = 0;; ++it) {
    evaluate(pb, st, z, false);  // of the state, only its working set
    if (!R_.allFinite()) return false;
    const double size = (R_.array() / chord_tol_.array()).abs().maxCoeff();
    if (size <= 1.0) break;
    if (it == kChordIterations) return false;
    if (size > 0.25 * last) {
      if (refactored) return false;
      factor_chord(pb, st, z);  // R_ evaluated again with the matrix
      if (!chord_valid_) return false;
      refactored = true;
    }
    last = size;
    chord_step_ = chord_lu_.solve(R_);
    z -= chord_step_;
    ++out.iterations;
  }
  trial = st;
  unpack(pb, trial, z);
  if (!within_bounds(pb, trial)) return false;
  trial.least_squares = false;
  finish(pb, trial, out);
  out.working_sets = 1;
  std::swap(st, trial);
  return true;
}

TaskTrajectory TaskSolver::solve_trajectory(TaskKind kind, const Eigen::Ref<const MatrixX>& targets, const VectorX* q0) {
  const int S = model_.n_segments, steps = static_cast<int>(targets.rows());
  const int width = kind == TaskKind::tip ? 3 : 3 * S;
  if (targets.cols() != width)
    throw std::invalid_argument(std::string(kind == TaskKind::tip ? "tips" : "directions") + ": expected " +
                                std::to_string(width) + " values per step, got " + std::to_string(targets.cols()));
  for (int s = 0; s < steps; ++s) {
    if (!targets.row(s).allFinite())
      throw std::invalid_argument(std::string(kind == TaskKind::tip ? "tips" : "directions") + "[" +
                                  std::to_string(s) + "] is not finite");
    if (kind == TaskKind::directions)
      for (int k = 0; k < S; ++k)
        if (!(targets.row(s).segment<3>(3 * k).norm() > 0.0))
          throw std::invalid_argument("directions[" + std::to_string(s) + ", " + std::to_string(k) +
                                      "]: a zero vector has no direction");
  }
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");

  TaskTrajectory out;
  out.q.setConstant(steps, model_.nq, kNaN);
  out.T.setConstant(steps, kCablesPerSegment * S, kNaN);
  out.delta.setConstant(steps, kCablesPerSegment * S, kNaN);
  out.achieved.setConstant(steps, width, kNaN);
  out.taut.setConstant(steps, S, -1);
  out.stops.setZero(steps, model_.n);
  out.status.assign(steps, TaskStatus::max_iterations);
  out.iterations.setZero(steps);
  out.residual.setConstant(steps, kNaN);

  State last = start_state(q0), st, trial;  // st, trial: a step's storage, kept
  bool warm = false;
  chord_valid_ = false;
  path_count_ = 0;
  MatrixX target(3, kind == TaskKind::tip ? 1 : S), last_target;
  for (int s = 0; s < steps; ++s) {
    for (int c = 0; c < target.cols(); ++c) target.col(c) = targets.row(s).segment<3>(3 * c).transpose();
    st = last;
    TaskResult r;
    const bool chorded = warm && continue_step(kind, target, last_target, st, trial, r);
    bool ok = chorded || (warm ? solve_step(kind, target, st, r)
                               : q0 != nullptr ? reach(kind, target, st, r) : solve_cold(kind, target, st, r));
    if (!ok && warm) {  // along a path from the last converged step
      st = last;
      const int spent = r.iterations;
      r = TaskResult();
      r.iterations = spent;
      ok = reach(kind, target, st, r);
    }
    out.status[s] = r.status;
    out.iterations[s] = r.iterations;
    if (!ok) {
      ++out.failed_steps;
      continue;
    }
    last = st;
    last_target = target;
    warm = true;
    // a new factorisation where the step did not come by a fast chord
    const Problem pb = problem(kind, target, !st.least_squares);
    if (!chorded || r.iterations > kRefactorAfter) prime_chord(pb, st);
    remember(pb, st, target);
    out.residual[s] = r.residual;
    if (!r.reachable) ++out.unreachable_steps;
    out.q.row(s) = r.q.transpose();
    for (int k = 0; k < S; ++k) {
      out.taut(s, k) = r.taut[k];
      for (int j = 0; j < kCablesPerSegment; ++j) {
        out.T(s, kCablesPerSegment * k + j) = r.T(j, k);
        out.delta(s, kCablesPerSegment * k + j) = r.delta(j, k);
      }
    }
    for (int c = 0; c < r.achieved.cols(); ++c) out.achieved.row(s).segment<3>(3 * c) = r.achieved.col(c).transpose();
    for (int i : r.stops) out.stops(s, i - 1) = 1;
  }
  return out;
}

}  // namespace usrt
