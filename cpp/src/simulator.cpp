#include "usrt/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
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
      root_delta_(kCablesPerSegment, model.n_segments) {
  options_.validate();
}

Simulator::~Simulator() = default;

void Simulator::residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) {
  update_targets(t);
  dae_.residual(trajectory_ ? &targets_ : nullptr, taut_, y, yp, F);
}

void Simulator::jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> J) {
  update_targets(t);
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

TautSets Simulator::choose_taut(const VectorX& q, const VectorX& v) {
  // the first taut sets in the search order whose consistent tensions are all >= 0
  VectorX vdot;
  MatrixX T;
  for (const TautSets& taut : every_taut_set(model_.n_segments))
    if (dae_.consistent_rates(&targets_, taut, q, v, vdot, T) && T.minCoeff() >= -options_.tension_tolerance)
      return taut;
  throw std::runtime_error("simulate: no taut set gives non-negative tensions at the initial state");
}

SimulationResult Simulator::simulate(const Trajectory& trajectory, const VectorX& t_out, const VectorX* q0,
                                     const VectorX* v0) {
  if (trajectory.channels() != (trajectory.kind() == Trajectory::Kind::joint_angles
                                    ? model_.nq
                                    : kCablesPerSegment * model_.n_segments))
    throw std::invalid_argument("trajectory: its channels do not match this tail");
  check_times(t_out, trajectory.t_begin(), trajectory.t_end());
  trajectory_ = &trajectory;
  targets_time_ = root_targets_time_ = std::numeric_limits<double>::quiet_NaN();
  update_targets(t_out[0]);
  VectorX q, v = v0 != nullptr ? *v0 : VectorX::Zero(model_.nq);
  if (v0 != nullptr) check_configuration(model_, *v0, "v0");
  TautSets taut;
  if (q0 == nullptr) {
    StaticSolver statics(model_);
    const VectorX guess = trajectory.kind() == Trajectory::Kind::joint_angles ? trajectory.joint_angles_at(t_out[0])
                                                                             : VectorX::Zero(model_.nq);
    const StaticResult r = statics.solve(targets_.delta, &guess, nullptr, nullptr, &targets_.rate);
    if (!r.converged) throw std::runtime_error("simulate: the static start did not solve: " + r.message);
    q = r.q;
    taut = r.taut;
  } else {
    check_configuration(model_, *q0, "q0");
    q = *q0;
    taut = choose_taut(q, v);
  }
  return run(&trajectory, t_out, q, v, taut);
}

SimulationResult Simulator::simulate_passive(const VectorX& q0, const VectorX& v0, const VectorX& t_out) {
  check_configuration(model_, q0, "q0");
  check_configuration(model_, v0, "v0");
  check_times(t_out, t_out.size() ? t_out[0] : 0.0, std::numeric_limits<double>::infinity());
  trajectory_ = nullptr;
  return run(nullptr, t_out, q0, v0, TautSets(model_.n_segments, 0));
}

bool Simulator::switch_taut_sets(const std::vector<int>& found, const Eigen::Ref<const VectorX>& tensions,
                                 const VectorX& q, const VectorX& v, VectorX& vdot, MatrixX& T) {
  const int S = model_.n_segments;
  const MatrixX delta = displacements(q);
  // physical: taut tensions >= 0, slack cables not stretched (a cable taut until now lies
  // on its constraint, up to the integration error: it is released as it is)
  auto physical = [&](const TautSets& taut) {
    if (!dae_.consistent_rates(&targets_, taut, q, v, vdot, T)) return false;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j) {
        if (taut[k] >> j & 1) {
          if (T(j, k) < -options_.tension_tolerance) return false;
        } else if (!(taut_[k] >> j & 1) && targets_.delta(j, k) - delta(j, k) < -options_.slack_tolerance) {
          return false;
        }
      }
    return true;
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
    std::vector<int>& o = candidates[k];
    o.push_back(m);  // unchanged, for segments without a root
    if (rule != m) o.insert(o.begin(), rule);
    if (plain != m && plain != rule && taut_count(plain) < 3) o.insert(o.begin() + 1, plain);
    for (int x : kSegmentTautSets)
      if (std::find(o.begin(), o.end(), x) == o.end()) o.push_back(x);
  }
  for (const TautSets& taut : in_search_order(candidates)) {
    if (taut == taut_) continue;  // the set that just failed
    if (physical(taut)) {
      taut_ = taut;
      return true;
    }
  }
  return false;
}

void Simulator::record(SimulationResult& res, int i, const Eigen::Ref<const VectorX>& state) {
  const int nq = model_.nq, nc = kCablesPerSegment * model_.n_segments;
  res.q.row(i) = state.head(nq).transpose();
  res.v.row(i) = state.segment(nq, nq).transpose();
  res.T.row(i) = state.tail(nc).transpose();
  if (has_cable_friction(model_)) {
    const Eigen::Map<const MatrixX> T(state.data() + 2 * nq, kCablesPerSegment, model_.n_segments);
    MatrixX motor(kCablesPerSegment, model_.n_segments);
    motor_tensions_at(model_, root_data_, state.head(nq), state.segment(nq, nq), T, motor);
    res.motor_T.row(i) = Eigen::Map<const VectorX>(motor.data(), nc).transpose();
  } else {
    res.motor_T.row(i) = res.T.row(i);
  }
  const MatrixX& d = displacements(state.head(nq));
  res.delta.row(i) = Eigen::Map<const VectorX>(d.data(), nc).transpose();
  for (int k = 0; k < model_.n_segments; ++k) res.taut(i, k) = taut_[k];
  res.outputs = i + 1;
  if (progress_ && i > 0) progress_(i + 1, static_cast<int>(res.t.size()));  // the start is not a step
}

void Simulator::fail(SimulationResult& res, const std::string& what, double t, const std::string& flag) {
  add(res.stats, ida_->stats());
  throw SimulationError(what, t, flag, res);
}

void Simulator::switch_at_root(SimulationResult& res, double t) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S;
  // a cable reached zero tension or was stretched: change the taut sets
  const std::vector<int> found = ida_->roots_found();
  Eigen::Map<VectorX> state = ida_->y();
  const TautSets before = taut_;
  update_targets(t);
  const VectorX qs = state.head(nq), vs = state.segment(nq, nq);
  VectorX vdot;
  MatrixX T;
  if (!switch_taut_sets(found, state.tail(nc), qs, vs, vdot, T))
    fail(res, "no taut set is consistent after a switch at t = " + std::to_string(t), t, "NO_PHYSICAL_TAUT_SET");
  // a cable drawn taut snaps to its commanded rate (impulsive tension), then v' and T follow
  bool taken_up = false;
  for (int k = 0; k < S; ++k) taken_up |= (taut_[k] & ~before[k]) != 0;
  VectorX v_after = vs;
  if (taken_up) {
    MatrixX impulse;
    if (!dae_.impact(targets_, taut_, qs, v_after, impulse) ||
        !dae_.consistent_rates(&targets_, taut_, qs, v_after, vdot, T))
      fail(res, "the cables drawn taut at t = " + std::to_string(t) + " cannot be held", t, "NO_PHYSICAL_TAUT_SET");
    state.segment(nq, nq) = v_after;
  }
  for (int k = 0; k < S; ++k)
    if (taut_[k] != before[k]) {
      bool released = false;
      for (int j = 0; j < kCablesPerSegment; ++j) released |= found[kCablesPerSegment * k + j] && (before[k] >> j & 1);
      res.events.push_back({t, k, before[k], taut_[k], released ? "tension" : "stretch"});
    }
  if (static_cast<int>(res.events.size()) > options_.max_events)
    fail(res, "more than " + std::to_string(options_.max_events) + " switches (chattering)", t, "TOO_MANY_EVENTS");
  state.tail(nc) = Eigen::Map<const VectorX>(T.data(), nc);
  Eigen::Map<VectorX> rates = ida_->yp();
  rates.head(nq) = v_after;
  rates.segment(nq, nq) = vdot;
  rates.tail(nc).setZero();
}

SimulationResult Simulator::run(const Trajectory* trajectory, const VectorX& t_out, VectorX q, VectorX v,
                                TautSets taut) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S, n = dae_.size();
  const int outputs = static_cast<int>(t_out.size());
  SimulationResult res;
  res.t = t_out;
  res.q.setConstant(outputs, nq, std::numeric_limits<double>::quiet_NaN());
  res.v = res.q;
  res.T.setConstant(outputs, nc, std::numeric_limits<double>::quiet_NaN());
  res.delta = res.T;
  res.motor_T = res.T;
  res.taut.setConstant(outputs, S, -1);
  taut_ = taut;
  slack_.assign(S, 0);

  // consistent start
  const double t0 = t_out[0];
  update_targets(t0);
  VectorX vdot;
  MatrixX T;
  if (!dae_.consistent_rates(trajectory ? &targets_ : nullptr, taut_, q, v, vdot, T))
    throw std::runtime_error("simulate: the initial block system is singular");
  VectorX y(n), yp = VectorX::Zero(n);
  y << q, v, Eigen::Map<const VectorX>(T.data(), nc);
  yp.head(nq) = v;
  yp.segment(nq, nq) = vdot;

  IdaSettings settings = tail_ida_settings(model_, options_.rtol, options_.atol, options_.max_steps);
  settings.jacobian_reuse_steps = kJacobianReuseSteps;
  if (trajectory != nullptr) {
    settings.stop_time = trajectory->t_end();
    settings.roots = nc;
  }
  ida_.reset();
  ida_ = std::make_unique<IdaIntegrator>(static_cast<DaeSystem&>(*this), settings, t0, y, yp);

  // IDA steps on its own (one step a call); the outputs that a step passes are read from
  // its interpolating polynomial, and the root functions are looked at once a step
  record(res, 0, ida_->y());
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
        record(res, next, ida_->interpolate(t_out[next]));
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
