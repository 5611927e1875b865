#include "usrt/statics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "usrt/cables.hpp"
#include "usrt/joint_equations.hpp"

namespace usrt {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int combo_count(int n_segments) {
  int c = 1;
  for (int k = 0; k < n_segments; ++k) c *= kCablesPerSegment;
  return c;
}
std::vector<int> combo_followers(int index, int n_segments) {
  std::vector<int> f(n_segments);
  for (int k = 0; k < n_segments; ++k, index /= kCablesPerSegment) f[k] = index % kCablesPerSegment;
  return f;
}
int combo_index(const std::vector<int>& f) {
  int index = 0;
  for (int k = static_cast<int>(f.size()) - 1; k >= 0; --k) index = index * kCablesPerSegment + f[k];
  return index;
}
int hamming(const std::vector<int>& a, const std::vector<int>& b) {
  int d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d += a[k] != b[k];
  return d;
}
}  // namespace

const char* to_string(StaticStatus s) {
  switch (s) {
    case StaticStatus::converged: return "converged";
    case StaticStatus::max_iterations: return "max_iterations";
    case StaticStatus::line_search_failed: return "line_search_failed";
    case StaticStatus::singular_jacobian: return "singular_jacobian";
    case StaticStatus::no_physical_pairs: return "no_physical_pairs";
  }
  return "unknown";
}

void StaticOptions::validate() const {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    throw std::invalid_argument("StaticOptions.tolerance: must be a finite value > 0");
  if (max_iterations < 1) throw std::invalid_argument("StaticOptions.max_iterations: must be >= 1");
  if (!(tension_tolerance >= 0.0) || !std::isfinite(tension_tolerance))
    throw std::invalid_argument("StaticOptions.tension_tolerance: must be a finite value >= 0");
  if (!(max_step > 0.0) || !std::isfinite(max_step))
    throw std::invalid_argument("StaticOptions.max_step: must be a finite value > 0");
}

struct StaticSolver::Attempt {
  VectorX x;  // q, then the tensioned pairs' tensions
  double residual = std::numeric_limits<double>::infinity();
  int iterations = 0;
  StaticStatus status = StaticStatus::max_iterations;
  bool converged() const { return status == StaticStatus::converged; }
};

StaticSolver::StaticSolver(const TailModel& model, StaticOptions options)
    : model_(model), options_(options), data_(model) {
  options_.validate();
  T_ = MatrixX::Zero(kCablesPerSegment, model.n_segments);
  dfdq_ = MatrixX::Zero(model.nq, model.nq);
  forces_ = VectorX::Zero(model.nq);
  row_ = VectorX::Zero(model.nq);
}

void StaticSolver::evaluate(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& followers,
                            const VectorX& x, bool with_jacobian) {
  const int nq = model_.nq;
  const int m = static_cast<int>(x.size());
  F_.resize(m);
  T_.setZero();
  if (delta_des != nullptr)
    for (int k = 0; k < model_.n_segments; ++k) {
      int a, b;
      tensioned_pair(followers[k], a, b);
      T_(a, k) = x[nq + 2 * k];
      T_(b, k) = x[nq + 2 * k + 1];
    }
  static_forces(model_, data_, x.head(nq), T_, forces_, with_jacobian ? &dfdq_ : nullptr);
  F_.head(nq) = forces_;
  if (with_jacobian) {
    jac_.setZero(m, m);
    jac_.topLeftCorner(nq, nq) = dfdq_;
  }
  if (delta_des == nullptr) return;
  const double l0 = model_.params.l_h2h0;
  for (int k = 0; k < model_.n_segments; ++k) {
    int pair[2];
    tensioned_pair(followers[k], pair[0], pair[1]);
    for (int p = 0; p < 2; ++p) {
      const int j = pair[p], r = nq + 2 * k + p;
      double delta = 0.0;
      for (int i = 1; i <= model_.seg_end[k]; ++i) delta += data_.sub[i].ell[j] - l0;
      F_[r] = delta - (*delta_des)(j, k);
      if (with_jacobian) {
        cable_jacobian_row(model_, data_, j, k, row_);
        jac_.block(0, r, nq, 1) = -row_;
        jac_.block(r, 0, 1, nq) = row_.transpose();
      }
    }
  }
}

StaticSolver::Attempt StaticSolver::newton(const Eigen::Ref<const MatrixX>* delta_des,
                                           const std::vector<int>& followers, const VectorX& q0,
                                           const MatrixX* T0) {
  const int nq = model_.nq;
  const int nt = delta_des != nullptr ? 2 * model_.n_segments : 0;
  Attempt a;
  a.x = VectorX::Zero(nq + nt);
  a.x.head(nq) = q0;

  if (nt > 0) {
    if (T0 != nullptr) {
      for (int k = 0; k < model_.n_segments; ++k) {
        int i, j;
        tensioned_pair(followers[k], i, j);
        a.x[nq + 2 * k] = (*T0)(i, k);
        a.x[nq + 2 * k + 1] = (*T0)(j, k);
      }
    } else {
      // least-squares tensions balancing the joint rows at q0
      evaluate(delta_des, followers, a.x, true);
      const MatrixX Jp = jac_.bottomLeftCorner(nt, nq);
      a.x.tail(nt) = (Jp * Jp.transpose()).ldlt().solve(Jp * F_.head(nq));
    }
  }

  // merit weights: cable rows (m) scaled to moments (N m) by a joint stiffness over the hole radius
  double k_mean = 0.0;
  for (double k : model_.params.k_cp) k_mean += k;
  k_mean /= model_.n;
  const double w_cable = std::max(k_mean, 0.1) / model_.params.r_hl;
  auto merit = [&](const VectorX& F) {
    return 0.5 * (F.head(nq).squaredNorm() + w_cable * w_cable * F.tail(nt).squaredNorm());
  };

  evaluate(delta_des, followers, a.x, true);
  a.residual = F_.allFinite() ? F_.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
  for (a.iterations = 0;; ++a.iterations) {
    if (a.residual <= options_.tolerance) {
      a.status = StaticStatus::converged;
      return a;
    }
    if (a.iterations == options_.max_iterations || !std::isfinite(a.residual)) {
      a.status = StaticStatus::max_iterations;
      return a;
    }
    lu_.compute(jac_);
    const VectorX step = lu_.solve(-F_);
    if (!step.allFinite() || lu_.rcond() < 1e-14) {
      a.status = StaticStatus::singular_jacobian;
      return a;
    }
    const double step_q = step.head(nq).lpNorm<Eigen::Infinity>();
    double alpha = step_q > options_.max_step ? options_.max_step / step_q : 1.0;
    const double merit0 = merit(F_);
    bool accepted = false;
    for (int ls = 0; ls < 40 && !accepted; ++ls, alpha *= 0.5) {
      const VectorX x_try = a.x + alpha * step;
      evaluate(delta_des, followers, x_try, true);
      if (F_.allFinite() && merit(F_) <= (1.0 - 2e-4 * alpha) * merit0) {
        a.x = x_try;
        a.residual = F_.lpNorm<Eigen::Infinity>();
        accepted = true;
      }
    }
    if (!accepted) {
      a.status = StaticStatus::line_search_failed;
      return a;
    }
  }
}

bool StaticSolver::physical(const Attempt& a) const {
  if (!a.converged()) return false;
  const int nq = model_.nq;
  for (Eigen::Index r = nq; r < a.x.size(); ++r)
    if (a.x[r] < -options_.tension_tolerance) return false;
  return true;
}

StaticResult StaticSolver::finish(const Attempt& a, const Eigen::Ref<const MatrixX>* delta_des,
                                  const std::vector<int>& followers) {
  const int nq = model_.nq, S = model_.n_segments;
  StaticResult r;
  r.converged = a.converged();
  r.status = a.status;
  r.iterations = a.iterations;
  r.residual = a.residual;
  r.follower = followers;
  r.q = VectorX::Constant(nq, kNaN);
  r.T = MatrixX::Constant(kCablesPerSegment, S, kNaN);
  r.delta = MatrixX::Constant(kCablesPerSegment, S, kNaN);
  r.follower_stretch = VectorX::Constant(delta_des != nullptr ? S : 0, kNaN);
  if (!r.converged) {
    char residual[32];
    std::snprintf(residual, sizeof residual, "%.3e", a.residual);
    r.message = std::string("static solve did not converge (") + to_string(a.status) + ") after " +
                std::to_string(a.iterations) + " iterations, residual " + residual;
    return r;
  }
  // data_ holds the evaluation at a.x: the last one Newton accepted
  r.q = a.x.head(nq);
  r.T.setZero();
  cable_displacements(model_, data_, r.delta);
  if (delta_des != nullptr)
    for (int k = 0; k < S; ++k) {
      int i, j;
      tensioned_pair(followers[k], i, j);
      r.T(i, k) = a.x[nq + 2 * k];
      r.T(j, k) = a.x[nq + 2 * k + 1];
      r.follower_stretch[k] = r.delta(followers[k], k) - (*delta_des)(followers[k], k);
    }
  r.message = "converged";
  r.physical = physical(a);
  return r;
}

namespace {
void check_delta(const TailModel& model, const Eigen::Ref<const MatrixX>& delta_des) {
  if (delta_des.rows() != kCablesPerSegment || delta_des.cols() != model.n_segments)
    throw std::invalid_argument("delta_des: expected shape (3, " + std::to_string(model.n_segments) + "), got (" +
                                std::to_string(delta_des.rows()) + ", " + std::to_string(delta_des.cols()) + ")");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (!std::isfinite(delta_des(j, k)))
        throw std::invalid_argument("delta_des[" + std::to_string(j) + ", " + std::to_string(k) + "] is not finite");
}
void check_followers(const TailModel& model, const std::vector<int>& f) {
  if (static_cast<int>(f.size()) != model.n_segments)
    throw std::invalid_argument("followers: expected one per segment (" + std::to_string(model.n_segments) + ")");
  for (int x : f)
    if (x < 0 || x >= kCablesPerSegment) throw std::invalid_argument("followers: cable index out of range 0..2");
}
void check_tensions(const TailModel& model, const MatrixX* T0) {
  if (T0 == nullptr) return;
  if (T0->rows() != kCablesPerSegment || T0->cols() != model.n_segments || !T0->allFinite())
    throw std::invalid_argument("T0: expected finite shape (3, " + std::to_string(model.n_segments) + ")");
}
}  // namespace

StaticResult StaticSolver::solve_fixed(const Eigen::Ref<const MatrixX>& delta_des, const std::vector<int>& followers,
                                       const VectorX* q0, const MatrixX* T0) {
  check_delta(model_, delta_des);
  check_followers(model_, followers);
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  check_tensions(model_, T0);
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  const Attempt a = newton(&delta_des, followers, start, T0);
  StaticResult r = finish(a, &delta_des, followers);
  r.pair_choices = 1;
  if (r.converged && !physical(a)) {
    // the caller fixed the pairs; report the answer but say it is not physical
    r.message = "converged, but a tensioned cable would push (negative tension)";
  }
  return r;
}

StaticResult StaticSolver::solve(const Eigen::Ref<const MatrixX>& delta_des, const VectorX* q0, const MatrixX* T0,
                                 const std::vector<int>* followers0) {
  check_delta(model_, delta_des);
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  check_tensions(model_, T0);
  if (followers0 != nullptr) check_followers(model_, *followers0);
  const int S = model_.n_segments, n_combos = combo_count(S);
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);

  std::vector<bool> tried(n_combos, false);
  int total_iterations = 0, choices = 0;
  StaticResult best;             // physical answer kept (cold search)
  bool have_best = false;
  StaticResult failure;          // most informative failure
  bool have_failure = false;
  double best_stretch = std::numeric_limits<double>::infinity();

  auto attempt = [&](const std::vector<int>& f, std::vector<int>* proposal) -> bool {
    tried[combo_index(f)] = true;
    ++choices;
    const Attempt a = newton(&delta_des, f, start, T0);
    total_iterations += a.iterations;
    StaticResult r = finish(a, &delta_des, f);
    if (physical(a)) {
      double stretch = 0.0;
      for (int k = 0; k < S; ++k) stretch = std::max(stretch, r.follower_stretch[k]);
      if (!have_best || stretch < best_stretch) {
        best = std::move(r);
        best_stretch = stretch;
        have_best = true;
      }
      return true;
    }
    if (a.converged()) {
      // a cable pushes: make it the follower, tension the slack one
      if (proposal != nullptr) {
        *proposal = f;
        const int nq = model_.nq;
        for (int k = 0; k < S; ++k) {
          int i, j;
          tensioned_pair(f[k], i, j);
          const double ti = a.x[nq + 2 * k], tj = a.x[nq + 2 * k + 1];
          if (std::min(ti, tj) < -options_.tension_tolerance) (*proposal)[k] = ti < tj ? i : j;
        }
      }
      if (!have_failure || failure.status != StaticStatus::no_physical_pairs) {
        failure = finish(Attempt{VectorX(), a.residual, a.iterations, StaticStatus::no_physical_pairs}, &delta_des, f);
        have_failure = true;
      }
    } else if (!have_failure) {
      failure = std::move(r);
      have_failure = true;
    }
    return false;
  };

  if (followers0 != nullptr) {
    // continuation: follow the sign of the tensions from the previous pairs, then the nearest others
    std::vector<int> f = *followers0, proposal;
    while (true) {
      proposal.clear();
      if (attempt(f, &proposal)) break;
      if (!proposal.empty() && !tried[combo_index(proposal)]) {
        f = proposal;
        continue;
      }
      int next = -1, next_distance = S + 1;
      for (int c = 0; c < n_combos; ++c) {
        if (tried[c]) continue;
        const int dist = hamming(combo_followers(c, S), *followers0);
        if (dist < next_distance) {
          next = c;
          next_distance = dist;
        }
      }
      if (next < 0) break;
      f = combo_followers(next, S);
    }
  } else {
    for (int c = 0; c < n_combos; ++c) attempt(combo_followers(c, S), nullptr);
  }

  StaticResult r = have_best ? std::move(best) : std::move(failure);
  if (!have_best) {
    r.converged = false;
    r.q.setConstant(kNaN);
    r.T.setConstant(kNaN);
    r.delta.setConstant(kNaN);
    if (r.status == StaticStatus::no_physical_pairs)
      r.message = "no choice of tensioned pairs gives non-negative tensions (" + std::to_string(choices) +
                  " tried)";
  }
  r.iterations = total_iterations;
  r.pair_choices = choices;
  return r;
}

StaticResult StaticSolver::solve_unloaded(const VectorX* q0) {
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  const std::vector<int> none;
  const Attempt a = newton(nullptr, none, start, nullptr);
  StaticResult r = finish(a, nullptr, none);
  r.pair_choices = 0;
  if (r.converged) r.T.setZero();
  return r;
}

StaticTrajectory StaticSolver::solve_trajectory(const Eigen::Ref<const MatrixX>& delta_seq, const VectorX* q0) {
  const int S = model_.n_segments, steps = static_cast<int>(delta_seq.rows());
  if (delta_seq.cols() != kCablesPerSegment * S)
    throw std::invalid_argument("delta_des_seq: expected " + std::to_string(kCablesPerSegment * S) +
                                " displacements per step, got " + std::to_string(delta_seq.cols()));
  for (int s = 0; s < steps; ++s)
    for (int c = 0; c < delta_seq.cols(); ++c)
      if (!std::isfinite(delta_seq(s, c)))
        throw std::invalid_argument("delta_des_seq[" + std::to_string(s) + "] is not finite");
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");

  StaticTrajectory out;
  out.q.setConstant(steps, model_.nq, kNaN);
  out.T.setConstant(steps, kCablesPerSegment * S, kNaN);
  out.follower.setConstant(steps, S, -1);
  out.status.assign(steps, StaticStatus::max_iterations);
  out.iterations.setZero(steps);
  out.residual.setConstant(steps, kNaN);

  MatrixX delta(kCablesPerSegment, S);
  VectorX q_warm = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  MatrixX T_warm;
  std::vector<int> f_warm;
  for (int s = 0; s < steps; ++s) {
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) delta(j, k) = delta_seq(s, kCablesPerSegment * k + j);
    const bool warm = !f_warm.empty();
    const StaticResult r = solve(delta, &q_warm, warm ? &T_warm : nullptr, warm ? &f_warm : nullptr);
    out.status[s] = r.status;
    out.iterations[s] = r.iterations;
    out.residual[s] = r.residual;
    if (!r.converged) {
      ++out.failed_steps;
      continue;
    }
    out.q.row(s) = r.q.transpose();
    for (int k = 0; k < S; ++k) {
      out.follower(s, k) = r.follower[k];
      for (int j = 0; j < kCablesPerSegment; ++j) out.T(s, kCablesPerSegment * k + j) = r.T(j, k);
    }
    q_warm = r.q;
    T_warm = r.T;
    f_warm = r.follower;
  }
  return out;
}

}  // namespace usrt
