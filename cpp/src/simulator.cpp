#include "usrt/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "usrt/body_wrench.hpp"
#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/statics.hpp"

namespace usrt {

void SimulationOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(rtol)) throw std::invalid_argument("SimulationOptions.rtol: must be a finite value > 0");
  if (!positive(atol)) throw std::invalid_argument("SimulationOptions.atol: must be a finite value > 0");
  if (max_steps < 1) throw std::invalid_argument("SimulationOptions.max_steps: must be >= 1");
  if (max_events < 0) throw std::invalid_argument("SimulationOptions.max_events: must be >= 0");
  if (!(tension_tolerance >= 0) || !(slack_tolerance >= 0))
    throw std::invalid_argument("SimulationOptions: tolerances must be >= 0");
}

namespace {
void check_times(const VectorX& t_out, double t_begin, double t_end) {
  if (t_out.size() < 1) throw std::invalid_argument("t_out: needs at least one output time");
  for (Eigen::Index i = 0; i < t_out.size(); ++i) {
    if (!std::isfinite(t_out[i])) throw std::invalid_argument("t_out[" + std::to_string(i) + "] is not finite");
    if (i > 0 && !(t_out[i] > t_out[i - 1]))
      throw std::invalid_argument("t_out[" + std::to_string(i) + "] does not increase");
  }
  if (t_out[0] < t_begin || t_out[t_out.size() - 1] > t_end)
    throw std::invalid_argument("t_out: outside the trajectory's time range [" + std::to_string(t_begin) + ", " +
                                std::to_string(t_end) + "]");
}

// taut sets as the CSV files write them (docs/model.md section 5a): (12, 3), 0 for none
std::string describe(const TautSets& taut) {
  std::string out = "(";
  for (std::size_t k = 0; k < taut.size(); ++k) {
    if (k > 0) out += ", ";
    if (taut[k] == 0) out += "0";
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (taut[k] >> j & 1) out += std::to_string(j + 1);
  }
  return out + ")";
}

void add(IntegratorStats& into, const IntegratorStats& s) {
  into.steps += s.steps;
  into.residual_evals += s.residual_evals;
  into.jacobian_evals += s.jacobian_evals;
  into.nonlinear_iterations += s.nonlinear_iterations;
  into.error_test_failures += s.error_test_failures;
  into.nonlinear_failures += s.nonlinear_failures;
  into.matrix_setups += s.matrix_setups;
}
}  // namespace

Simulator::Simulator(const TailModel& model, SimulationOptions options)
    : model_(model),
      options_(options),
      dae_(model),
      traj_data_(model),
      root_data_(model),
      output_data_(model),
      root_delta_(kCablesPerSegment, model.n_segments),
      output_motor_(kCablesPerSegment, model.n_segments),
      released_rate_(kCablesPerSegment, model.n_segments),
      released_accel_(kCablesPerSegment, model.n_segments) {
  options_.validate();
}

Simulator::~Simulator() = default;

void Simulator::residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) {
  update_targets(t);
  update_base(t);
  dae_.residual(trajectory_ ? &targets_ : nullptr, taut_, y, yp, F);
}

void Simulator::jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> J) {
  update_targets(t);
  update_base(t);
  dae_.jacobian(taut_, y, yp, cj, J);
}

void Simulator::reform_jacobian(double cj, Eigen::Ref<MatrixX> J) { dae_.reform_jacobian(cj, J); }

void Simulator::roots(double t, const Eigen::Ref<const VectorX>& y, double* g) {
  const int nq = model_.nq, S = model_.n_segments;
  for (int k = 0; k < S; ++k) slack_[k] = ~taut_[k] & 0b111;
  const MatrixX& delta = displacements(y.head(nq), &slack_);
  const MatrixX& delta_des = desired_displacements(t);
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * k + j;
      g[r] = (taut_[k] >> j & 1) ? y[2 * nq + r] + options_.tension_tolerance
                                   : delta_des(j, k) - delta(j, k) + options_.slack_tolerance;
    }
}

void Simulator::update_targets(double t) {
  // IDA asks for the same time many times over (Newton iterations, roots)
  if (trajectory_ == nullptr || t == targets_time_) return;
  trajectory_->cable_targets(model_, traj_data_, t, targets_);
  targets_time_ = t;
}

void Simulator::update_base(double t) {
  if (mount_.base == nullptr || t == base_time_) return;
  dae_.set_base(mount_.base->state(model_, t));
  base_time_ = t;
}

BaseState Simulator::start_gravity(double t) const {
  BaseState b = level_base(model_);
  if (mount_.base != nullptr) b.gravity = mount_.base->state(model_, t).gravity;
  if (mount_.body != nullptr)
    b.gravity = mount_.body_state.orientation.normalized().conjugate() * (-model_.params.g * Eigen::Vector3d::UnitX());
  return b;
}

void Simulator::mount(const Mount& mount, double t_begin, double t_end) {
  if (mount.base != nullptr && mount.body != nullptr)
    throw std::invalid_argument("mount: a prescribed base or a floating body, not both");
  if (mount.base != nullptr && (t_begin < mount.base->t_begin() || t_end > mount.base->t_end()))
    throw std::invalid_argument("base: its motion covers [" + std::to_string(mount.base->t_begin()) + ", " +
                                std::to_string(mount.base->t_end()) + "] s, the run needs [" + std::to_string(t_begin) +
                                ", " + std::to_string(t_end) + "] s");
  if (mount.body != nullptr) {
    const BodyState& b = mount.body_state;
    if (!b.orientation.coeffs().allFinite() || std::abs(b.orientation.norm() - 1.0) > 1e-6)
      throw std::invalid_argument("body_state.orientation: not a unit quaternion (w, x, y, z)");
    if (!b.position.allFinite() || !b.velocity.allFinite() || !b.angular_velocity.allFinite())
      throw std::invalid_argument("body_state: not finite");
  }
  mount_ = mount;
  dae_.set_body(mount.body);  // validates the body
  dae_.set_base(level_base(model_));
  base_time_ = std::numeric_limits<double>::quiet_NaN();
}

const MatrixX& Simulator::desired_displacements(double t) {
  // the root functions also look between steps (output times, root bisection): there
  // delta_des alone, without evicting the residual's targets
  if (t == targets_time_) return targets_.delta;
  if (t != root_targets_time_) {
    trajectory_->displacement_targets(model_, traj_data_, t, root_targets_);
    root_targets_time_ = t;
  }
  return root_targets_.delta;
}

const MatrixX& Simulator::displacements(const Eigen::Ref<const VectorX>& q, const TautSets* wanted) {
  joint_trig(model_, root_data_, q);
  cable_displacements_from_trig(model_, root_data_, root_delta_, wanted);
  return root_delta_;
}

TautSets Simulator::choose_taut(const VectorX& y) {
  // the first taut sets in the search order whose consistent tensions are all >= 0
  const int nc = kCablesPerSegment * model_.n_segments;
  VectorX ys, yp;
  for (const TautSets& taut : every_taut_set(model_.n_segments)) {
    ys = y;
    if (dae_.consistent_state(&targets_, taut, ys, yp) &&
        ys.segment(2 * model_.nq, nc).minCoeff() >= -options_.tension_tolerance)
      return taut;
  }
  throw std::runtime_error("simulate: no taut set gives non-negative tensions at the initial state");
}

SimulationResult Simulator::simulate(const Trajectory& trajectory, const VectorX& t_out, const VectorX* q0,
                                     const VectorX* v0, const Mount& mount) {
  if (trajectory.channels() != (trajectory.kind() == Trajectory::Kind::joint_angles
                                    ? model_.nq
                                    : kCablesPerSegment * model_.n_segments))
    throw std::invalid_argument("trajectory: its channels do not match this tail");
  check_times(t_out, trajectory.t_begin(), trajectory.t_end());
  this->mount(mount, t_out[0], t_out[t_out.size() - 1]);
  trajectory_ = &trajectory;
  targets_time_ = root_targets_time_ = std::numeric_limits<double>::quiet_NaN();
  update_targets(t_out[0]);
  VectorX q, v = v0 != nullptr ? *v0 : VectorX::Zero(model_.nq);
  if (v0 != nullptr) check_configuration(model_, *v0, "v0");
  TautSets taut;
  if (q0 == nullptr) {
    StaticSolver statics(model_);
    statics.set_base(start_gravity(t_out[0]));
    const VectorX guess = trajectory.kind() == Trajectory::Kind::joint_angles ? trajectory.joint_angles_at(t_out[0])
                                                                             : VectorX::Zero(model_.nq);
    const StaticResult r = statics.solve(targets_.delta, &guess, nullptr, nullptr, &targets_.rate);
    if (!r.converged) throw std::runtime_error("simulate: the static start did not solve: " + r.message);
    q = r.q;
    taut = r.taut;
  } else {
    check_configuration(model_, *q0, "q0");
    q = *q0;
    update_base(t_out[0]);
    taut = choose_taut(initial_state(q, v));
  }
  return run(&trajectory, t_out, q, v, taut);
}

SimulationResult Simulator::simulate_passive(const VectorX& q0, const VectorX& v0, const VectorX& t_out,
                                             const Mount& mount) {
  check_configuration(model_, q0, "q0");
  check_configuration(model_, v0, "v0");
  check_times(t_out, t_out.size() ? t_out[0] : 0.0, std::numeric_limits<double>::infinity());
  this->mount(mount, t_out[0], t_out[t_out.size() - 1]);
  trajectory_ = nullptr;
  return run(nullptr, t_out, q0, v0, TautSets(model_.n_segments, 0));
}

bool Simulator::switch_taut_sets(const std::vector<int>& found, VectorX& y, VectorX& yp) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S;
  const MatrixX delta = displacements(y.head(nq));
  const VectorX tensions = y.segment(2 * nq, nc);
  VectorX trial, trial_rates;
  const TautSets no_impact(S, 0);
  switch_solves_.clear();  // a new state before the switch
  // physical: taut tensions >= 0, slack cables not stretched (a cable taut until now lies
  // on its constraint, up to the integration error: it is released as it is); judged at
  // the velocity before the switch, or (after_impact) after the impact of the cables the
  // set draws taut where one of them was found stretched (DaeModel::impact)
  tried_.clear();
  std::vector<int> rules(S, 0);  // each segment's set by the switching rule (filled below)
  const double rate_tol = 1e-9 + kRelativeTolerance * targets_.rate.cwiseAbs().maxCoeff();
  auto reject = [&](const TautSets& taut, const char* condition, int k, int j, double value) {
    if (tried_.size() < kTriedReported / 2) tried_.push_back(describe(taut) + ": " + condition + " of segment " +
                                                         std::to_string(k + 1) + " cable " + std::to_string(j + 1) +
                                                         " " + std::to_string(value));
    return false;
  };
  // how the cables taut until now that `taut` releases leave their constraints, at the state
  // (trial, trial_rates): after an impact at a rate >= 0 -- else one is stretched at once,
  // past its root function's zero where no root is found -- and, where released_slacken,
  // slackening: a released cable leaves with zero tension and no relative rate, so its
  // stabilised constraint row (as if taut) >= 0 at the new v' -- else it would be stretched
  // at once (a tension root answered by a stretch root)
  auto leave = [&](const TautSets& taut, bool after_impact, bool released_slacken) {
    joint_trig(model_, root_data_, trial.head(nq));
    cable_motion(model_, root_data_, trial.segment(nq, nq), trial_rates.segment(nq, nq), root_delta_, released_rate_,
                 released_accel_);
    const Parameters& p = model_.params;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) {
        if (!(taut_[k] >> j & 1) || (taut[k] >> j & 1)) continue;
        const double rate = targets_.rate(j, k) - released_rate_(j, k);
        if (after_impact && rate < -rate_tol) return reject(taut, "slack rate after the impact (m/s)", k, j, rate);
        const double row =
            targets_.accel(j, k) - released_accel_(j, k) + p.kp * (targets_.delta(j, k) - root_delta_(j, k)) + p.kv * rate;
        if (released_slacken && row < -kReleaseTolerance) return reject(taut, "slack acceleration (m/s^2)", k, j, row);
      }
    return true;
  };
  auto physical = [&](const TautSets& taut, bool after_impact, bool released_slacken) {
    bool contact = false;  // a cable found stretched is drawn taut
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        contact |= found[kCablesPerSegment * k + j] && !(taut_[k] >> j & 1) && (taut[k] >> j & 1);
    if (after_impact && !contact) return false;  // judged so already
    // besides the follower taking over in a pair (the switching rule), a cable is drawn taut
    // only at its constraint (found stretched, or within the root's tolerance of it): one
    // slack by more would be jerked onto it by the stabilisation
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (taut[k] != rules[k] && (taut[k] >> j & 1) && !(taut_[k] >> j & 1) && !found[kCablesPerSegment * k + j] &&
            targets_.delta(j, k) - delta(j, k) > 2.0 * options_.slack_tolerance)
          return reject(taut, "slack of a cable drawn taut (m)", k, j, targets_.delta(j, k) - delta(j, k));
    if (!consistent_after(y, after_impact ? taut : no_impact, taut, trial, trial_rates)) return false;
    bool released = false;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) {
        if (taut[k] >> j & 1) {
          if (trial[2 * nq + kCablesPerSegment * k + j] < -options_.tension_tolerance)
            return reject(taut, "tension (N)", k, j, trial[2 * nq + kCablesPerSegment * k + j]);
        } else if (taut_[k] >> j & 1) {
          released = true;
        } else if (targets_.delta(j, k) - delta(j, k) < -options_.slack_tolerance) {
          return reject(taut, "slack (m)", k, j, targets_.delta(j, k) - delta(j, k));
        }
      }
    return !released || leave(taut, after_impact, released_slacken);
  };
  // candidates per segment, most likely first: the switching rule (docs/model.md section 5),
  // the plain release or take-up, then every other set
  std::vector<std::vector<int>> candidates(S);
  for (int k = 0; k < S; ++k) {
    const int m = taut_[k];
    int rule = m, plain = m;
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!found[kCablesPerSegment * k + j]) continue;
      if (m >> j & 1) {
        rule = release(rule, j);
        plain &= ~(1 << j);
      } else {
        int up = rule | (1 << j);
        if (taut_count(up) == 3) {  // in place of the weaker taut cable
          int weakest = -1;
          for (int x = 0; x < kCablesPerSegment; ++x)
            if (x != j && (up >> x & 1) && (weakest < 0 || tensions[kCablesPerSegment * k + x] <
                                                               tensions[kCablesPerSegment * k + weakest]))
              weakest = x;
          up &= ~(1 << weakest);
        }
        rule = up;
        plain |= 1 << j;
      }
    }
    rules[k] = rule;
    std::vector<int>& o = candidates[k];
    o.push_back(m);  // unchanged, for segments without a root
    if (rule != m) o.insert(o.begin(), rule);
    if (plain != m && plain != rule && taut_count(plain) < 3) o.insert(o.begin() + 1, plain);
    for (int x : kSegmentTautSets)
      if (std::find(o.begin(), o.end(), x) == o.end()) o.push_back(x);
  }
  // first as the switching rule has it: judged before the switch, then any cable drawn
  // taut snaps to its commanded rate; where none holds so, a stretched cable's impact
  // decides -- at the velocity before it, a cable stretched at a finite rate would have to
  // push to stop the rate it arrived with (a start from rest inside a moving trajectory,
  // a segment hanging on one cable as its others are drawn in). Sets whose released
  // cables slacken come first; the rest only where none of those holds.
  const std::vector<TautSets> order = in_search_order(candidates);
  for (const bool released_slacken : {true, false})
    for (const bool after_impact : {false, true})
      for (const TautSets& taut : order) {
        if (taut == taut_) continue;  // the set that just failed
        if (!physical(taut, after_impact, released_slacken)) continue;
        bool taken_up = false;
        for (int k = 0; k < S; ++k) taken_up |= (taut[k] & ~taut_[k]) != 0;
        if (!after_impact && taken_up) {
          // (trial's q and v are y's: the impact and the consistent state after it are
          // those physical(taut, true, ...) meets)
          if (!consistent_after(y, taut, taut, trial, trial_rates)) continue;
          // the tensions after the impact are those the run starts from: none may push
          Eigen::Index r = 0;
          const double least = trial.segment(2 * nq, nc).minCoeff(&r);
          if (least < -options_.tension_tolerance) {
            reject(taut, "tension after the impact (N)", static_cast<int>(r) / kCablesPerSegment,
                   static_cast<int>(r) % kCablesPerSegment, least);
            continue;
          }
          // and the cables it releases leave as after any impact
          if (!leave(taut, true, released_slacken)) continue;
        }
        taut_ = taut;
        y = trial;
        yp = trial_rates;
        return true;
      }
  return complementary_switch(found, y, yp);
}

bool Simulator::impacted(const VectorX& y, const TautSets& set, VectorX& after, MatrixX& impulse) {
  const int key = taut_set_index(set);
  for (const SwitchSolve& s : switch_solves_)
    if (s.impact == key && s.taut < 0) {
      after = s.y;
      impulse = s.impulse;
      return s.ok;
    }
  after = y;
  const bool ok = dae_.impact(targets_, set, after, impulse);
  switch_solves_.push_back({key, -1, ok, after, VectorX(), impulse});
  return ok;
}

bool Simulator::consistent_after(const VectorX& y, const TautSets& impact, const TautSets& taut, VectorX& out,
                                 VectorX& rates) {
  const int key = taut_set_index(impact), taut_key = taut_set_index(taut);
  for (const SwitchSolve& s : switch_solves_)
    if (s.impact == key && s.taut == taut_key) {
      out = s.y;
      rates = s.yp;
      return s.ok;
    }
  MatrixX impulse;
  const bool ok = impacted(y, impact, out, impulse) && dae_.consistent_state(&targets_, taut, out, rates);
  switch_solves_.push_back({key, taut_key, ok, out, rates, MatrixX()});
  return ok;
}

bool Simulator::complementary_switch(const std::vector<int>& found, VectorX& y, VectorX& yp) {
  // The switch's own complementarity (docs/model.md section 5), where no set of the search
  // above holds: several cables at their constraint at once (a take-up as another releases,
  // both cables of a pair). The cables at their constraint -- taut, found, or slack within
  // the root's tolerance -- first meet an impact: those in the impact set I snap to their
  // commanded rates with impulses >= 0, the others leave at a rate >= 0. Then the cables of
  // I split into the taut set A (tensions >= 0) and the slack rest, whose stabilised rows
  // (as if taut) are >= 0. A cable drawn in by the impact may so go slack at once.
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S;
  const Parameters& p = model_.params;
  const MatrixX delta = displacements(y.head(nq));
  std::vector<int> boundary(S, 0), newly(S, 0);
  for (int k = 0; k < S; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const bool at = (taut_[k] >> j & 1) || found[kCablesPerSegment * k + j] ||
                      targets_.delta(j, k) - delta(j, k) <= 2.0 * options_.slack_tolerance;
      if (at) boundary[k] |= 1 << j;
      if (at && !(taut_[k] >> j & 1)) newly[k] |= 1 << j;
    }
  // the subsets of each segment's boundary, in the search order; all three cables last (a
  // segment whose three cables are all commanded can have them all drawn in at once)
  auto subsets = [](const std::vector<int>& of) {
    std::vector<std::vector<int>> out(of.size());
    for (std::size_t k = 0; k < of.size(); ++k) {
      for (int x : kSegmentTautSets)
        if ((x & ~of[k]) == 0) out[k].push_back(x);
      if (of[k] == 0b111) out[k].push_back(0b111);
    }
    return in_search_order(out);
  };
  // tolerances from the problem's own scales: the root's slack tolerance through the
  // stabilisation, and a relative one on the impulses, rates and tensions
  const double rate_tol = 1e-9 + kRelativeTolerance * targets_.rate.cwiseAbs().maxCoeff();
  const double accel_tol = kReleaseTolerance + p.kp * 2.0 * options_.slack_tolerance + p.kv * rate_tol;
  VectorX after, settled, settled_rates;
  MatrixX impulse;
  for (const TautSets& impact_set : subsets(boundary)) {
    if (!impacted(y, impact_set, after, impulse)) continue;
    const double impulse_tol = kRelativeTolerance * std::max(1e-6, impulse.cwiseAbs().maxCoeff());
    joint_trig(model_, root_data_, after.head(nq));
    cable_motion(model_, root_data_, after.segment(nq, nq), VectorX::Zero(nq), root_delta_, released_rate_,
                 released_accel_);
    const char* violated = nullptr;
    int vk = 0, vj = 0;
    double value = 0;
    for (int k = 0; k < S && !violated; ++k)
      for (int j = 0; j < kCablesPerSegment && !violated; ++j) {
        vk = k;
        vj = j;
        if (impact_set[k] >> j & 1) {
          value = impulse(j, k);
          if (value < -impulse_tol) violated = "impulse (N s)";
        } else if (boundary[k] >> j & 1) {
          value = targets_.rate(j, k) - released_rate_(j, k);
          if (value < -rate_tol) violated = "slack rate (m/s)";
        }
      }
    if (violated) {
      if (tried_.size() < kTriedReported)
        tried_.push_back("impact of " + describe(impact_set) + ": " + violated + " of segment " + std::to_string(vk + 1) +
                         " cable " + std::to_string(vj + 1) + " " + std::to_string(value));
      continue;
    }
    for (const TautSets& taut : subsets(impact_set)) {
      bool drawn = false;  // something happens: a set changes, or a slack cable is drawn in
      for (int k = 0; k < S; ++k) drawn |= taut[k] != taut_[k] || (impact_set[k] & newly[k]) != 0;
      if (!drawn) continue;
      if (!consistent_after(y, impact_set, taut, settled, settled_rates)) continue;
      const double tension_tol =
          options_.tension_tolerance + kRelativeTolerance * settled.segment(2 * nq, nc).cwiseAbs().maxCoeff();
      joint_trig(model_, root_data_, settled.head(nq));
      cable_motion(model_, root_data_, settled.segment(nq, nq), settled_rates.segment(nq, nq), root_delta_,
                   released_rate_, released_accel_);
      violated = nullptr;
      for (int k = 0; k < S && !violated; ++k)
        for (int j = 0; j < kCablesPerSegment && !violated; ++j) {
          vk = k;
          vj = j;
          if (taut[k] >> j & 1) {
            value = settled[2 * nq + kCablesPerSegment * k + j];
            if (value < -tension_tol) violated = "tension (N)";
          } else if (impact_set[k] >> j & 1) {
            value = targets_.accel(j, k) - released_accel_(j, k) + p.kp * (targets_.delta(j, k) - root_delta_(j, k)) +
                    p.kv * (targets_.rate(j, k) - released_rate_(j, k));
            if (value < -accel_tol) violated = "slack acceleration (m/s^2)";
          }
        }
      if (violated) {
        if (tried_.size() < kTriedReported)
          tried_.push_back("impact of " + describe(impact_set) + ", then " + describe(taut) + ": " + violated +
                           " of segment " + std::to_string(vk + 1) + " cable " + std::to_string(vj + 1) + " " +
                           std::to_string(value));
        continue;
      }
      taut_ = taut;
      y = settled;
      yp = settled_rates;
      return true;
    }
  }
  return false;
}

void Simulator::record(SimulationResult& res, int i, double t, const Eigen::Ref<const VectorX>& state,
                       const Eigen::Ref<const VectorX>& rates) {
  const int nq = model_.nq, nc = kCablesPerSegment * model_.n_segments;
  const auto q = state.head(nq), v = state.segment(nq, nq), vdot = rates.segment(nq, nq);
  res.q.row(i) = q.transpose();
  res.v.row(i) = v.transpose();
  res.vdot.row(i) = vdot.transpose();
  res.T.row(i) = state.segment(2 * nq, nc).transpose();
  // one kinematic pass for the displacements, the motor tensions and the Newton-Euler pass
  // of the body wrench; with friction one pass over the chords for the first two
  TailData& d = output_data_;
  BodyState body;
  d.base = level_base(model_);
  if (mount_.body != nullptr) {
    dae_.body()->set_base(state, rates, d.base);
    body = dae_.body()->get(state);
  } else if (mount_.base != nullptr) {
    const BasePose pose = mount_.base->pose(t);
    d.base = base_state(model_, pose);
    body.orientation = pose.orientation;
    body.position = pose.position;
    body.velocity = pose.velocity;
    body.angular_velocity = pose.angular_velocity;
  }
  forward_kinematics(model_, d, q);
  if (has_cable_friction(model_)) {
    const Eigen::Map<const MatrixX> T(state.data() + 2 * nq, kCablesPerSegment, model_.n_segments);
    motor_tensions_from_trig(model_, d, v, T, output_motor_, &root_delta_);
    res.motor_T.row(i) = Eigen::Map<const VectorX>(output_motor_.data(), nc).transpose();
  } else {
    cable_displacements_from_trig(model_, d, root_delta_);
    res.motor_T.row(i) = res.T.row(i);
  }
  res.delta.row(i) = Eigen::Map<const VectorX>(root_delta_.data(), nc).transpose();
  forward_velocity(model_, d, v);
  forward_acceleration(model_, d, vdot);
  res.body_wrench.row(i) = body_wrench(model_, d).transpose();
  if (mount_.base != nullptr || mount_.body != nullptr) {
    res.body_position.row(i) = body.position.transpose();
    res.body_orientation.row(i) << body.orientation.w(), body.orientation.x(), body.orientation.y(), body.orientation.z();
    res.body_velocity.row(i) = body.velocity.transpose();
    res.body_angular_velocity.row(i) = body.angular_velocity.transpose();
  }
  for (int k = 0; k < model_.n_segments; ++k) res.taut(i, k) = taut_[k];
  res.outputs = i + 1;
  if (progress_ && i > 0) progress_(i + 1, static_cast<int>(res.t.size()));  // the start is not a step
}

void Simulator::fail(SimulationResult& res, const std::string& what, double t, const std::string& flag) {
  add(res.stats, ida_->stats());
  throw SimulationError(what, t, flag, res);
}

void Simulator::switch_at_root(SimulationResult& res, double t) {
  const int S = model_.n_segments;
  // a cable reached zero tension or was stretched: change the taut sets
  const std::vector<int> found = ida_->roots_found();
  const TautSets before = taut_;
  update_targets(t);
  update_base(t);
  VectorX y = ida_->y(), yp(y.size());
  normalise_body(y);
  if (!switch_taut_sets(found, y, yp)) {
    std::string what = "no taut set is consistent after a switch at t = " + std::to_string(t) + " from " +
                       describe(before) + " (cable root:";
    for (int r = 0; r < static_cast<int>(found.size()); ++r)
      if (found[r])
        what += " segment " + std::to_string(r / kCablesPerSegment + 1) + " cable " +
                std::to_string(r % kCablesPerSegment + 1);
    what += "); tried, with the first condition each violates:";
    for (const std::string& x : tried_) what += "\n  " + x;
    fail(res, what, t, "NO_PHYSICAL_TAUT_SET");
  }
  for (int k = 0; k < S; ++k)
    if (taut_[k] != before[k]) {
      bool released = false;
      for (int j = 0; j < kCablesPerSegment; ++j) released |= found[kCablesPerSegment * k + j] && (before[k] >> j & 1);
      res.events.push_back({t, k, before[k], taut_[k], released ? "tension" : "stretch"});
    }
  if (static_cast<int>(res.events.size()) > options_.max_events)
    fail(res, "more than " + std::to_string(options_.max_events) + " switches (chattering)", t, "TOO_MANY_EVENTS");
  ida_->y() = y;
  ida_->yp() = yp;
}

VectorX Simulator::initial_state(const VectorX& q, const VectorX& v) const {
  const int nq = model_.nq;
  VectorX y = VectorX::Zero(dae_.size());
  y.head(nq) = q;
  y.segment(nq, nq) = v;
  if (dae_.body() != nullptr) dae_.body()->put(mount_.body_state, y);
  return y;
}

void Simulator::normalise_body(VectorX& y) const {
  if (dae_.body() != nullptr) dae_.body()->put(dae_.body()->get(y), y);
}

SimulationResult Simulator::run(const Trajectory* trajectory, const VectorX& t_out, VectorX q, VectorX v,
                                TautSets taut) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S;
  const int outputs = static_cast<int>(t_out.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SimulationResult res;
  res.t = t_out;
  res.q.setConstant(outputs, nq, nan);
  res.v = res.vdot = res.q;
  res.T.setConstant(outputs, nc, nan);
  res.delta = res.T;
  res.motor_T = res.T;
  res.taut.setConstant(outputs, S, -1);
  res.body_wrench.setConstant(outputs, 6, nan);
  const int posed = mount_.base != nullptr || mount_.body != nullptr ? outputs : 0;
  res.body_position.setConstant(posed, 3, nan);
  res.body_orientation.setConstant(posed, 4, nan);
  res.body_velocity = res.body_angular_velocity = res.body_position;
  taut_ = taut;
  slack_.assign(S, 0);

  // consistent start
  const double t0 = t_out[0];
  update_targets(t0);
  update_base(t0);
  VectorX y = initial_state(q, v), yp;
  if (!dae_.consistent_state(trajectory ? &targets_ : nullptr, taut_, y, yp))
    throw std::runtime_error("simulate: the initial block system is singular");

  IdaSettings settings = dae_.ida_settings(options_.rtol, options_.atol, options_.max_steps);
  settings.jacobian_reuse_steps = kJacobianReuseSteps;
  if (trajectory != nullptr) {
    settings.stop_time = trajectory->t_end();
    settings.roots = nc;
  }
  if (mount_.base != nullptr) settings.stop_time = std::min(settings.stop_time, mount_.base->t_end());
  ida_.reset();
  ida_ = std::make_unique<IdaIntegrator>(static_cast<DaeSystem&>(*this), settings, t0, y, yp);

  // IDA steps on its own (one step a call); the outputs that a step passes are read from
  // its interpolating polynomial, and the root functions are looked at once a step
  record(res, 0, t0, ida_->y(), ida_->yp());
  int next = 1;                 // the next output to record
  long steps_since_output = 0;  // against max_steps, as IDA counts them in its normal mode
  while (next < outputs) {
    double t_reached = t0;
    bool root = false;
    try {
      root = ida_->step(t_out[outputs - 1], t_reached);
      if (++steps_since_output > options_.max_steps)
        fail(res,
             "IDA failed at t = " + std::to_string(t_reached) + ": more than " + std::to_string(options_.max_steps) +
                 " steps before the output at t = " + std::to_string(t_out[next]),
             t_reached, "IDA_TOO_MUCH_WORK");
      for (; next < outputs && t_out[next] <= t_reached; ++next) {
        const Eigen::Map<const VectorX> state = ida_->interpolate(t_out[next]);
        record(res, next, t_out[next], state, ida_->interpolate_rate(t_out[next]));
        steps_since_output = 0;
      }
    } catch (const IdaError& e) {
      fail(res, e.what(), e.t, e.flag);
    }
    if (!root || next == outputs) continue;
    switch_at_root(res, t_reached);
    add(res.stats, ida_->stats());
    // restart a thousandth of the step size reached: the switch excites the tail's fast
    // modes (joint damping on light links, ~1e3 1/s), which a first step near the old one
    // meets with a run of error-test failures; from there IDA doubles its way back up
    const double h_last = ida_->last_step();
    ida_->restart(t_reached, h_last > 0.0 ? 1e-3 * h_last : 0.0);
  }
  add(res.stats, ida_->stats());
  return res;
}

}  // namespace usrt
