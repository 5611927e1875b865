#include "usrt/statics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

const char* to_string(StaticStatus s) {
  switch (s) {
    case StaticStatus::converged: return "converged";
    case StaticStatus::max_iterations: return "max_iterations";
    case StaticStatus::line_search_failed: return "line_search_failed";
    case StaticStatus::singular_jacobian: return "singular_jacobian";
    case StaticStatus::no_physical_set: return "no_physical_set";
  }
  return "unknown";
}

void StaticOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(tolerance)) throw std::invalid_argument("StaticOptions.tolerance: must be a finite value > 0");
  if (max_iterations < 1) throw std::invalid_argument("StaticOptions.max_iterations: must be >= 1");
  if (!nonnegative(tension_tolerance))
    throw std::invalid_argument("StaticOptions.tension_tolerance: must be a finite value >= 0");
  if (!positive(max_step)) throw std::invalid_argument("StaticOptions.max_step: must be a finite value > 0");
  if (!nonnegative(slack_tolerance))
    throw std::invalid_argument("StaticOptions.slack_tolerance: must be a finite value >= 0");
}

struct StaticSolver::Attempt {
  VectorX x;  // q, then the taut cables' tensions (segment by segment, cables ascending)
  double residual = std::numeric_limits<double>::infinity();
  int iterations = 0;
  StaticStatus status = StaticStatus::max_iterations;
};

StaticSolver::StaticSolver(const TailModel& model, StaticOptions options)
    : model_(model), options_(options), data_(model) {
  options_.validate();
  T_ = MatrixX::Zero(kCablesPerSegment, model.n_segments);
  Jf_ = MatrixX::Zero(kCablesPerSegment * model.n_segments, model.nq);
  dfdq_ = MatrixX::Zero(model.nq, model.nq);
  forces_ = VectorX::Zero(model.nq);
  row_ = VectorX::Zero(model.nq);
  lu_wrap_ = MatrixX::Zero(kCablesPerSegment, model.n_segments);
  search_order_ = every_taut_set(model.n_segments);
  tried_.assign(taut_set_count(model.n_segments), 0);
}

void StaticSolver::set_base(const BaseState& base) {
  if (!base.gravity.allFinite()) throw std::invalid_argument("base: gravity is not finite");
  if (base.angular_velocity.squaredNorm() != 0.0 || base.angular_acceleration.squaredNorm() != 0.0 ||
      base.acceleration.squaredNorm() != 0.0)
    throw std::invalid_argument(
        "base: statics takes a still base (no angular velocity, angular acceleration or acceleration); "
        "a moving base has no static solution: use the dynamic model");
  data_.base = base;
}

void StaticSolver::evaluate(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& taut,
                            const VectorX& x, bool with_jacobian) {
  const int nq = model_.nq;
  const int m = static_cast<int>(x.size());
  F_.resize(m);
  T_.setZero();
  if (delta_des != nullptr)
    for (int k = 0, r = nq; k < model_.n_segments; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (taut[k] >> j & 1) T_(j, k) = x[r++];
  static_forces(model_, data_, x.head(nq), T_, forces_, with_jacobian ? &dfdq_ : nullptr, rate_);
  F_.head(nq) = forces_;
  if (with_jacobian) {
    jac_.setZero(m, m);
    jac_.topLeftCorner(nq, nq) = dfdq_;
  }
  if (delta_des == nullptr) return;
  const bool friction = has_cable_friction(model_);
  if (friction && with_jacobian) friction_cable_jacobian(model_, data_, Jf_);
  const double l0 = model_.params.l_h2h0;
  for (int k = 0, r = nq; k < model_.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!(taut[k] >> j & 1)) continue;
      double delta = 0.0;
      for (int i = 1; i <= model_.seg_end[k]; ++i) delta += data_.sub[i].chords.ell[j] - l0;
      F_[r] = delta - (*delta_des)(j, k);
      if (with_jacobian) {
        cable_jacobian_row(model_, data_, j, k, row_);
        if (friction) jac_.block(0, r, nq, 1) = -Jf_.row(kCablesPerSegment * k + j).transpose();
        else jac_.block(0, r, nq, 1) = -row_;
        jac_.block(r, 0, 1, nq) = row_.transpose();
      }
      ++r;
    }
}

// The chord tensions scale by exp(s mu Psi): once a cable's sliding direction has turned
// since the factorisation by more than a few percent of its joint rows (a reversal of the
// commanded rate), the kept Jacobian is that far off and its chord steps crawl, step after
// step, while each still cuts the residual fourfold; a fresh one is cheaper.
bool StaticSolver::sliding_turned() const {
  if (!has_cable_friction(model_) || lu_sliding_.size() == 0) return false;
  constexpr double kTurn = 0.01;  // largest change of a chord tension's log the kept Jacobian takes
  const double v_eps = model_.params.v_eps;
  for (int k = 0; k < model_.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const double s = rate_ != nullptr ? -std::tanh((*rate_)(j, k) / v_eps) : 0.0;  // still: no sliding
      if (std::abs(s - lu_sliding_(j, k)) * lu_wrap_(j, k) > kTurn) return true;
    }
  return false;
}

StaticSolver::Attempt StaticSolver::newton(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& taut,
                                           const VectorX& q0, const MatrixX* T0) {
  const int nq = model_.nq;
  const int nt = delta_des != nullptr ? taut_cables(taut) : 0;
  Attempt a;
  a.x = VectorX::Zero(nq + nt);
  a.x.head(nq) = q0;

  if (nt > 0) {
    if (T0 != nullptr) {
      for (int k = 0, r = nq; k < model_.n_segments; ++k)
        for (int j = 0; j < kCablesPerSegment; ++j)
          if (taut[k] >> j & 1) a.x[r++] = (*T0)(j, k);
    } else {
      // least-squares tensions balancing the joint rows at q0
      evaluate(delta_des, taut, a.x, true);
      const MatrixX Jt = -jac_.topRightCorner(nq, nt).transpose();  // minus the rows' derivative in T
      a.x.tail(nt) = (Jt * Jt.transpose()).ldlt().solve(Jt * F_.head(nq));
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

  // chord Newton: the factored Jacobian is kept while each full step cuts the residual
  // at least fourfold -- across iterations and across solves with the same taut sets (a
  // trajectory's next step); otherwise a fresh one at the current point, with Armijo
  // backtracking along its step
  const bool reuse = lu_taut_valid_ && lu_loaded_ == (delta_des != nullptr) && lu_taut_ == taut &&
                     lu_.rows() == nq + nt && (delta_des == nullptr || !sliding_turned());
  evaluate(delta_des, taut, a.x, !reuse);
  a.residual = F_.allFinite() ? F_.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
  bool fresh = false;  // lu_ factors the Jacobian at a.x
  auto refactor = [&]() {
    lu_.compute(jac_);
    lu_taut_ = taut;
    lu_loaded_ = delta_des != nullptr;
    lu_taut_valid_ = lu_.rcond() >= 1e-14;
    if (has_cable_friction(model_) && delta_des != nullptr) {
      const CableFrictionState& f = data_.friction;
      lu_sliding_ = f.sliding;
      for (int k = 0; k < model_.n_segments; ++k)
        for (int j = 0; j < kCablesPerSegment; ++j)
          lu_wrap_(j, k) = model_.params.mu_cable * f.wrap(kCablesPerSegment * k + j, 1);
    }
    fresh = true;
    return lu_taut_valid_;
  };
  if (!reuse && std::isfinite(a.residual) && a.residual > options_.tolerance && !refactor()) {
    a.status = StaticStatus::singular_jacobian;
    return a;
  }
  for (a.iterations = 0;; ++a.iterations) {
    if (a.residual <= options_.tolerance) {
      a.status = StaticStatus::converged;
      return a;
    }
    if (a.iterations == options_.max_iterations || !std::isfinite(a.residual)) {
      a.status = StaticStatus::max_iterations;
      return a;
    }
    VectorX step = lu_.solve(-F_);
    if (!fresh) {
      const double step_q = step.head(nq).lpNorm<Eigen::Infinity>();
      if (step.allFinite() && step_q <= options_.max_step) {
        const VectorX x_try = a.x + step;
        evaluate(delta_des, taut, x_try, false);
        const double r = F_.allFinite() ? F_.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::infinity();
        if (r <= 0.25 * a.residual) {
          a.x = x_try;
          a.residual = r;
          continue;
        }
      }
      // the kept Jacobian no longer contracts: a fresh one at a.x (data_ back at a.x too)
      evaluate(delta_des, taut, a.x, true);
      if (!refactor()) {
        a.status = StaticStatus::singular_jacobian;
        return a;
      }
      step = lu_.solve(-F_);
    }
    if (!step.allFinite()) {
      a.status = StaticStatus::singular_jacobian;
      return a;
    }
    const double step_q = step.head(nq).lpNorm<Eigen::Infinity>();
    double alpha = step_q > options_.max_step ? options_.max_step / step_q : 1.0;
    const double merit0 = merit(F_);
    bool accepted = false;
    for (int ls = 0; ls < 40 && !accepted; ++ls, alpha *= 0.5) {
      const VectorX x_try = a.x + alpha * step;
      evaluate(delta_des, taut, x_try, false);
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
    fresh = false;  // lu_ now lags a.x: the next step is a chord step
  }
}

StaticResult StaticSolver::finish(const Attempt& a, const Eigen::Ref<const MatrixX>* delta_des,
                                  const std::vector<int>& taut) {
  const int nq = model_.nq, S = model_.n_segments;
  StaticResult r;
  r.converged = a.status == StaticStatus::converged;
  r.status = a.status;
  r.iterations = a.iterations;
  r.residual = a.residual;
  r.taut = taut;
  r.q = VectorX::Constant(nq, kNaN);
  r.T = MatrixX::Constant(kCablesPerSegment, S, kNaN);
  r.motor_tensions = r.T;
  r.delta = MatrixX::Constant(kCablesPerSegment, S, kNaN);
  r.stretch = MatrixX::Constant(kCablesPerSegment, delta_des != nullptr ? S : 0, kNaN);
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
  r.body_wrench = static_body_wrench(model_, data_);
  r.physical = true;
  if (delta_des != nullptr) {
    r.stretch = r.delta - *delta_des;
    r.follower_stretch = -std::numeric_limits<double>::infinity();
    for (int k = 0, row = nq; k < S; ++k) {
      const bool pair = taut_count(taut[k]) == 2;
      for (int j = 0; j < kCablesPerSegment; ++j) {
        if (taut[k] >> j & 1) {
          r.T(j, k) = a.x[row++];
          r.physical &= r.T(j, k) >= -options_.tension_tolerance;
        } else if (pair) {
          r.follower_stretch = std::max(r.follower_stretch, r.stretch(j, k));
        } else if (taut_count(taut[k]) < 2) {
          r.physical &= r.stretch(j, k) <= options_.slack_tolerance;
        }
      }
    }
  }
  if (!std::isfinite(r.follower_stretch)) r.follower_stretch = 0.0;  // no pair
  if (has_cable_friction(model_) && delta_des != nullptr) {
    forward_motor_gains(model_, data_);
    motor_tensions(model_, data_, r.T, r.motor_tensions);
  } else {
    r.motor_tensions = r.T;
  }
  r.message = r.physical ? "converged" : "converged, but a taut cable pushes or a slack one is stretched";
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
void check_taut(const TailModel& model, const std::vector<int>& taut) {
  if (static_cast<int>(taut.size()) != model.n_segments)
    throw std::invalid_argument("taut: expected one set per segment (" + std::to_string(model.n_segments) + ")");
  for (int m : taut)
    if (m < 0 || m > 0b111) throw std::invalid_argument("taut: set mask out of range 0..7");
}
void check_rate(const TailModel& model, const MatrixX* rate) {
  if (rate == nullptr) return;
  if (rate->rows() != kCablesPerSegment || rate->cols() != model.n_segments || !rate->allFinite())
    throw std::invalid_argument("delta_rate: expected finite shape (3, " + std::to_string(model.n_segments) + ")");
}
void check_tensions(const TailModel& model, const MatrixX* T0) {
  if (T0 == nullptr) return;
  if (T0->rows() != kCablesPerSegment || T0->cols() != model.n_segments || !T0->allFinite())
    throw std::invalid_argument("T0: expected finite shape (3, " + std::to_string(model.n_segments) + ")");
}

// Neighbouring taut sets that mend a converged but unphysical answer, most likely first:
// a pushing cable of a pair hands over to the follower (docs/model.md section 5), or is
// released; a stretched slack cable of a segment with fewer than two taut is taken up.
std::vector<std::vector<int>> proposals(const StaticResult& r, double tension_tol, double slack_tol) {
  const int S = static_cast<int>(r.taut.size());
  std::vector<std::vector<int>> options(S);
  bool any = false;
  for (int k = 0; k < S; ++k) {
    const int m = r.taut[k];
    int pushing = -1, stretched = -1;
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (m >> j & 1) {
        if (r.T(j, k) < -tension_tol && (pushing < 0 || r.T(j, k) < r.T(pushing, k))) pushing = j;
      } else if (taut_count(m) < 2 && r.stretch(j, k) > slack_tol &&
                 (stretched < 0 || r.stretch(j, k) > r.stretch(stretched, k))) {
        stretched = j;
      }
    }
    std::vector<int>& o = options[k];
    if (pushing >= 0) {
      const int released = m & ~(1 << pushing);
      if (taut_count(m) == 2) o.push_back(released | (~m & 0b111));  // hand over to the slack cable
      o.push_back(released);
      if (stretched >= 0) o.push_back(released | (1 << stretched));
    } else if (stretched >= 0) {
      o.push_back(m | (1 << stretched));
    }
    any |= !o.empty();
    o.insert(o.begin(), m);  // option 0: keep
  }
  std::vector<std::vector<int>> out;
  if (!any) return out;
  // first choice everywhere, then each segment's alternatives one at a time
  std::vector<int> first(S);
  for (int k = 0; k < S; ++k) first[k] = options[k].size() > 1 ? options[k][1] : options[k][0];
  out.push_back(first);
  for (int k = 0; k < S; ++k)
    for (std::size_t i = 1; i < options[k].size(); ++i) {
      std::vector<int> p = r.taut;
      p[k] = options[k][i];
      out.push_back(p);
    }
  return out;
}
}  // namespace

StaticResult StaticSolver::solve_fixed(const Eigen::Ref<const MatrixX>& delta_des, const std::vector<int>& taut,
                                       const VectorX* q0, const MatrixX* T0, const MatrixX* delta_rate) {
  check_delta(model_, delta_des);
  check_taut(model_, taut);
  check_rate(model_, delta_rate);
  rate_ = delta_rate;
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  check_tensions(model_, T0);
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  StaticResult r = finish(newton(&delta_des, taut, start, T0), &delta_des, taut);
  r.taut_choices = 1;
  rate_ = nullptr;
  return r;
}

// One solve's search over taut sets: the choices tried, the work done and the most
// informative failure (converged but unphysical beats unconverged).
struct StaticSolver::Search {
  Search(const Eigen::Ref<const MatrixX>& delta_des, const VectorX& start, const MatrixX* T0)
      : delta_des(delta_des), start(start), T0(T0) {}
  const Eigen::Ref<const MatrixX>& delta_des;
  const VectorX& start;
  const MatrixX* T0;
  int iterations = 0, choices = 0;
  StaticResult failure;
  bool have_failure = false;
};

StaticResult StaticSolver::solve(const Eigen::Ref<const MatrixX>& delta_des, const VectorX* q0, const MatrixX* T0,
                                 const std::vector<int>* taut0, const MatrixX* delta_rate) {
  check_delta(model_, delta_des);
  check_rate(model_, delta_rate);
  rate_ = delta_rate;
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  check_tensions(model_, T0);
  if (taut0 != nullptr) check_taut(model_, *taut0);
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  std::fill(tried_.begin(), tried_.end(), 0);
  Search search(delta_des, start, T0);
  StaticResult r = taut0 != nullptr ? search_from(search, *taut0) : search_all(search);
  if (!r.physical) {
    r = search.failure;
    if (r.converged) {
      r.converged = false;
      r.status = StaticStatus::no_physical_set;
      r.message = "no choice of taut cables gives T >= 0 on the taut ones and no stretch on the slack ones (" +
                  std::to_string(search.choices) + " tried)";
    }
    r.physical = false;
    r.q.setConstant(kNaN);
    r.T.setConstant(kNaN);
    r.motor_tensions.setConstant(kNaN);
    r.delta.setConstant(kNaN);
    r.stretch.setConstant(kNaN);
  }
  r.iterations = search.iterations;
  r.taut_choices = search.choices;
  rate_ = nullptr;
  return r;
}

StaticResult StaticSolver::attempt(Search& search, const TautSets& taut) {
  tried_[taut_set_index(taut)] = 1;
  ++search.choices;
  StaticResult r = finish(newton(&search.delta_des, taut, search.start, search.T0), &search.delta_des, taut);
  search.iterations += r.iterations;
  if (!r.physical && (!search.have_failure || (r.converged && !search.failure.converged))) {
    search.failure = r;
    search.have_failure = true;
  }
  return r;
}

StaticResult StaticSolver::search_all(Search& search) {
  // in the search order: the all-pairs choices, keeping the physical one whose followers are
  // least stretched, until the first choice with a segment on one cable or none; that one
  // and the rest only while no pair has held (the first physical one is the answer)
  StaticResult best;
  for (const TautSets& taut : search_order_) {
    const bool pairs = all_pairs(taut);
    if (!pairs && best.physical) return best;
    StaticResult r = attempt(search, taut);
    if (!r.physical) continue;
    if (!pairs) return r;
    if (!best.physical || r.follower_stretch < best.follower_stretch) best = std::move(r);
  }
  return best;
}

StaticResult StaticSolver::search_from(Search& search, const TautSets& taut0) {
  // continuation: mend the previous sets as the answer asks, then the nearest others
  std::vector<TautSets> queue{taut0};
  while (true) {
    const TautSets* next = nullptr;
    while (!queue.empty() && next == nullptr) {
      if (!tried_[taut_set_index(queue.front())]) next = &queue.front();
      else queue.erase(queue.begin());
    }
    TautSets taut;
    if (next != nullptr) {
      taut = *next;
      queue.erase(queue.begin());
    } else {
      int best_distance = -1;
      for (const TautSets& c : search_order_) {
        if (tried_[taut_set_index(c)]) continue;
        const int d = changed_cables(c, taut0);
        if (best_distance < 0 || d < best_distance) {
          taut = c;
          best_distance = d;
        }
      }
      if (best_distance < 0) return StaticResult();
    }
    StaticResult r = attempt(search, taut);
    if (r.physical) return r;
    if (r.converged) {
      std::vector<TautSets> mend = proposals(r, options_.tension_tolerance, options_.slack_tolerance);
      queue.insert(queue.begin(), mend.begin(), mend.end());
    }
  }
}

StaticResult StaticSolver::solve_unloaded(const VectorX* q0) {
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  const VectorX start = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  const std::vector<int> none;
  rate_ = nullptr;
  StaticResult r = finish(newton(nullptr, none, start, nullptr), nullptr, none);
  r.taut_choices = 0;
  return r;
}

StaticTrajectory StaticSolver::solve_trajectory(const Eigen::Ref<const MatrixX>& delta_seq, const VectorX* q0,
                                                const MatrixX* T0, const std::vector<int>* taut0,
                                                const Eigen::Ref<const MatrixX>* rate_seq) {
  const int S = model_.n_segments, steps = static_cast<int>(delta_seq.rows());
  if (delta_seq.cols() != kCablesPerSegment * S)
    throw std::invalid_argument("delta_des_seq: expected " + std::to_string(kCablesPerSegment * S) +
                                " displacements per step, got " + std::to_string(delta_seq.cols()));
  for (int s = 0; s < steps; ++s)
    for (int c = 0; c < delta_seq.cols(); ++c)
      if (!std::isfinite(delta_seq(s, c)))
        throw std::invalid_argument("delta_des_seq[" + std::to_string(s) + "] is not finite");
  if (q0 != nullptr) check_configuration(model_, *q0, "q0");
  check_tensions(model_, T0);
  if (taut0 != nullptr) check_taut(model_, *taut0);
  if ((T0 == nullptr) != (taut0 == nullptr)) throw std::invalid_argument("T0 and taut0: give both or neither");
  if (rate_seq != nullptr && (rate_seq->rows() != steps || rate_seq->cols() != delta_seq.cols() || !rate_seq->allFinite()))
    throw std::invalid_argument("delta_rate_seq: expected finite rates of the shape of delta_des_seq");

  StaticTrajectory out;
  out.q.setConstant(steps, model_.nq, kNaN);
  out.T.setConstant(steps, kCablesPerSegment * S, kNaN);
  out.motor_T = out.T;
  out.taut.setConstant(steps, S, -1);
  out.status.assign(steps, StaticStatus::max_iterations);
  out.iterations.setZero(steps);
  out.residual.setConstant(steps, kNaN);
  out.body_wrench.setConstant(steps, 6, kNaN);

  MatrixX delta(kCablesPerSegment, S), rate(kCablesPerSegment, S);
  VectorX q_warm = q0 != nullptr ? *q0 : VectorX::Zero(model_.nq);
  MatrixX T_warm = T0 != nullptr ? *T0 : MatrixX();
  std::vector<int> taut_warm = taut0 != nullptr ? *taut0 : std::vector<int>();
  for (int s = 0; s < steps; ++s) {
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) {
        delta(j, k) = delta_seq(s, kCablesPerSegment * k + j);
        if (rate_seq != nullptr) rate(j, k) = (*rate_seq)(s, kCablesPerSegment * k + j);
      }
    const bool warm = !taut_warm.empty();
    const StaticResult r = solve(delta, &q_warm, warm ? &T_warm : nullptr, warm ? &taut_warm : nullptr,
                                 rate_seq != nullptr ? &rate : nullptr);
    out.status[s] = r.status;
    out.iterations[s] = r.iterations;
    out.residual[s] = r.residual;
    if (!r.converged) {
      ++out.failed_steps;
      continue;
    }
    out.q.row(s) = r.q.transpose();
    out.body_wrench.row(s) = r.body_wrench.transpose();
    for (int k = 0; k < S; ++k) {
      out.taut(s, k) = r.taut[k];
      for (int j = 0; j < kCablesPerSegment; ++j) {
        out.T(s, kCablesPerSegment * k + j) = r.T(j, k);
        out.motor_T(s, kCablesPerSegment * k + j) = r.motor_tensions(j, k);
      }
    }
    q_warm = r.q;
    T_warm = r.T;
    taut_warm = r.taut;
  }
  return out;
}

}  // namespace usrt
