#include "usrt/integrator.hpp"

#include <algorithm>
#include <iterator>
#include <cmath>
#include <limits>

#include "usrt/ida_handles.hpp"
#include "usrt/statics.hpp"

namespace usrt {

namespace {
const auto check = ida_check;
}  // namespace

void SimulationOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(rtol)) throw std::invalid_argument("SimulationOptions.rtol: must be a finite value > 0");
  if (!positive(atol)) throw std::invalid_argument("SimulationOptions.atol: must be a finite value > 0");
  if (max_steps < 1) throw std::invalid_argument("SimulationOptions.max_steps: must be >= 1");
  if (max_events < 0) throw std::invalid_argument("SimulationOptions.max_events: must be >= 0");
  if (!(tension_tolerance >= 0) || !(slack_tolerance >= 0))
    throw std::invalid_argument("SimulationOptions: tolerances must be >= 0");
}

// IDA's callbacks: no exception crosses into C; NaN asks IDA for a smaller step
struct Simulator::Callbacks {
  // targets at t and the state (y, y') copied in
  static int load(Simulator* s, realtype t, N_Vector yy, N_Vector yp) {
    const int n = s->dae_.size();
    s->update_targets(t);
    s->y_ = Eigen::Map<const VectorX>(N_VGetArrayPointer(yy), n);
    s->yp_ = Eigen::Map<const VectorX>(N_VGetArrayPointer(yp), n);
    return n;
  }
  static int residual(realtype t, N_Vector yy, N_Vector yp, N_Vector rr, void* user) {
    auto* s = static_cast<Simulator*>(user);
    try {
      const int n = load(s, t, yy, yp);
      Eigen::Map<VectorX> F(N_VGetArrayPointer(rr), n);
      s->dae_.residual(s->trajectory_ ? &s->targets_ : nullptr, s->taut_, s->y_, s->yp_, F);
      return all_finite(F.data(), F.size()) ? 0 : 1;
    } catch (...) {
      return -1;
    }
  }
  static int jacobian(realtype t, realtype cj, N_Vector yy, N_Vector yp, N_Vector, SUNMatrix J, void* user,
                      N_Vector, N_Vector, N_Vector) {
    auto* s = static_cast<Simulator*>(user);
    try {
      const int n = load(s, t, yy, yp);
      Eigen::Map<MatrixX> jac(SUNDenseMatrix_Data(J), n, n);  // column-major, like Eigen
      // IDA asks for a new matrix whenever cj has moved; dF/dy is re-evaluated only every
      // few steps, and at once when the last re-formed matrix was asked for again in the
      // same step (its Newton iteration failed)
      long step = 0;
      IDAGetNumSteps(s->ida_->mem, &step);
      if (s->jacobian_step_ >= 0 && step > s->reformed_step_ && step - s->jacobian_step_ < kJacobianReuseSteps) {
        s->dae_.reform_jacobian(cj, jac);
        s->reformed_step_ = step;
        ++s->reformed_;
      } else {
        s->dae_.jacobian(s->taut_, s->y_, s->yp_, cj, jac);
        s->jacobian_step_ = step;
        s->reformed_step_ = -1;
      }
      return all_finite(jac.data(), jac.size()) ? 0 : 1;
    } catch (...) {
      return -1;
    }
  }
  static int roots(realtype t, N_Vector yy, N_Vector, realtype* g, void* user) {
    auto* s = static_cast<Simulator*>(user);
    try {
      const TailModel& m = s->model_;
      const int nq = m.nq, S = m.n_segments;
      const double* y = N_VGetArrayPointer(yy);
      for (int k = 0; k < S; ++k) s->slack_[k] = ~s->taut_[k] & 0b111;
      const MatrixX& delta = s->dae_.displacements(Eigen::Map<const VectorX>(y, nq), &s->slack_);
      const MatrixX& delta_des = s->desired_displacements(t);
      for (int k = 0; k < S; ++k)
        for (int j = 0; j < kCablesPerSegment; ++j) {
          const int r = kCablesPerSegment * k + j;
          g[r] = (s->taut_[k] >> j & 1) ? y[2 * nq + r] + s->options_.tension_tolerance
                                          : delta_des(j, k) - delta(j, k) + s->options_.slack_tolerance;
        }
      return 0;
    } catch (...) {
      return -1;
    }
  }
};

Simulator::Simulator(const TailModel& model, SimulationOptions options)
    : model_(model), options_(options), dae_(model), traj_data_(model) {
  options_.validate();
}

Simulator::~Simulator() { delete ida_; }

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

int release(int mask, int j) {
  const int out = mask & ~(1 << j);
  return taut_count(mask) == 2 ? out | (~mask & 0b111) : out;  // a pair hands over to its follower
}
}  // namespace

std::vector<int> Simulator::choose_taut(const VectorX& q, const VectorX& v) {
  // the first taut set (pairs first) whose consistent tensions are all >= 0
  const int S = model_.n_segments;
  const std::vector<int> order(std::begin(kSearchedTautSets), std::end(kSearchedTautSets));
  int combos = 1;
  for (int k = 0; k < S; ++k) combos *= static_cast<int>(order.size());
  VectorX vdot;
  MatrixX T;
  for (int c = 0; c < combos; ++c) {
    std::vector<int> taut(S);
    for (int k = 0, x = c; k < S; ++k, x /= static_cast<int>(order.size())) taut[k] = order[x % order.size()];
    if (dae_.consistent_rates(&targets_, taut, q, v, vdot, T) && T.minCoeff() >= -options_.tension_tolerance)
      return taut;
  }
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
  std::vector<int> taut;
  if (q0 == nullptr) {
    StaticSolver statics(model_);
    const VectorX guess = trajectory.kind() == Trajectory::Kind::joint_angles ? trajectory.joint_angles_at(t_out[0])
                                                                             : VectorX::Zero(model_.nq);
    const StaticResult r = statics.solve(targets_.delta, &guess);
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
  return run(nullptr, t_out, q0, v0, std::vector<int>(model_.n_segments, 0));
}

bool Simulator::switch_taut_sets(const std::vector<int>& found, const Eigen::Ref<const VectorX>& tensions,
                                 const VectorX& q, const VectorX& v, VectorX& vdot, MatrixX& T) {
  const int S = model_.n_segments;
  const MatrixX delta = dae_.displacements(q);
  // physical: taut tensions >= 0, slack cables not stretched (a cable taut until now lies
  // on its constraint, up to the integration error: it is released as it is)
  auto physical = [&](const std::vector<int>& taut) {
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
  // candidates per segment, most likely first: the switching rule (MODEL.md section 5),
  // the plain release or take-up, then every other set
  std::vector<std::vector<int>> options(S);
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
    std::vector<int>& o = options[k];
    o.push_back(m);  // unchanged, for segments without a root
    if (rule != m) o.insert(o.begin(), rule);
    if (plain != m && plain != rule && taut_count(plain) < 3) o.insert(o.begin() + 1, plain);
    for (int x : kSearchedTautSets)
      if (std::find(o.begin(), o.end(), x) == o.end()) o.push_back(x);
  }
  // combinations in order of summed rank
  std::vector<int> idx(S, 0);
  int total = 1;
  for (int k = 0; k < S; ++k) total *= static_cast<int>(options[k].size());
  std::vector<std::pair<int, int>> order;  // (rank sum, combination)
  for (int c = 0; c < total; ++c) {
    int rank = 0;
    for (int k = 0, x = c; k < S; ++k) {
      rank += x % static_cast<int>(options[k].size());
      x /= static_cast<int>(options[k].size());
    }
    order.emplace_back(rank, c);
  }
  std::stable_sort(order.begin(), order.end());
  std::vector<int> taut(S);
  for (const auto& [rank, c] : order) {
    (void)rank;
    for (int k = 0, x = c; k < S; ++k) {
      taut[k] = options[k][x % options[k].size()];
      x /= static_cast<int>(options[k].size());
    }
    if (taut == taut_) continue;  // the set that just failed
    if (physical(taut)) {
      taut_ = taut;
      return true;
    }
  }
  return false;
}

SimulationResult Simulator::run(const Trajectory* trajectory, const VectorX& t_out, VectorX q, VectorX v,
                                std::vector<int> taut) {
  const int nq = model_.nq, S = model_.n_segments, nc = kCablesPerSegment * S, n = dae_.size();
  const int outputs = static_cast<int>(t_out.size());
  SimulationResult res;
  res.t = t_out;
  res.q.setConstant(outputs, nq, std::numeric_limits<double>::quiet_NaN());
  res.v = res.q;
  res.T.setConstant(outputs, nc, std::numeric_limits<double>::quiet_NaN());
  res.delta = res.T;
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

  delete ida_;
  ida_ = new IdaHandles(n, nq);
  IdaHandles& ida = *ida_;
  // tensions are algebraic
  ida.init(&Callbacks::residual, &Callbacks::jacobian, this, t0, y, yp, 2 * nq, options_.rtol, options_.atol,
           options_.max_steps);
  if (trajectory != nullptr) {
    check("IDASetStopTime", IDASetStopTime(ida.mem, trajectory->t_end()));
    check("IDARootInit", IDARootInit(ida.mem, nc, &Callbacks::roots));
    std::vector<int> direction(nc, -1);
    check("IDASetRootDirection", IDASetRootDirection(ida.mem, direction.data()));
  }

  jacobian_step_ = reformed_step_ = -1;
  reformed_ = 0;
  auto add_stats = [&] {  // IDA counts every matrix; jacobian_evals are the fresh ones
    ida.add_counters(res.stats);
    res.stats.jacobian_evals -= reformed_;
    reformed_ = 0;
  };
  auto record = [&](int i, N_Vector from) {
    const Eigen::Map<const VectorX> state(N_VGetArrayPointer(from), n);
    res.q.row(i) = state.head(nq).transpose();
    res.v.row(i) = state.segment(nq, nq).transpose();
    res.T.row(i) = state.tail(nc).transpose();
    const MatrixX& d = dae_.displacements(state.head(nq));
    res.delta.row(i) = Eigen::Map<const VectorX>(d.data(), nc).transpose();
    for (int k = 0; k < S; ++k) res.taut(i, k) = taut_[k];
    res.outputs = i + 1;
    if (progress_ && i > 0) progress_(i + 1, outputs);  // the start is not a step
  };
  auto fail = [&](const std::string& what, double t, const std::string& flag) {
    add_stats();
    throw SimulationError(what, t, flag, res);
  };

  // IDA steps on its own (one step a call); the outputs that a step passes are read from
  // its interpolating polynomial, and the root functions are looked at once a step
  record(0, ida.y);
  std::vector<int> found(nc);
  int next = 1;                // the next output to record
  long steps_since_output = 0;  // against max_steps, as IDA counts them in its normal mode
  while (next < outputs) {
    double t_reached = t0;
    const int flag = IDASolve(ida.mem, t_out[outputs - 1], &t_reached, ida.y, ida.yp, IDA_ONE_STEP);
    if (flag < 0)
      fail(std::string("IDA failed at t = ") + std::to_string(t_reached) + ": " + IDAGetReturnFlagName(flag),
           t_reached, IDAGetReturnFlagName(flag));
    if (++steps_since_output > options_.max_steps)
      fail("IDA failed at t = " + std::to_string(t_reached) + ": more than " + std::to_string(options_.max_steps) +
               " steps before the output at t = " + std::to_string(t_out[next]),
           t_reached, "IDA_TOO_MUCH_WORK");
    for (; next < outputs && t_out[next] <= t_reached; ++next) {
      check("IDAGetDky", IDAGetDky(ida.mem, t_out[next], 0, ida.dense));
      record(next, ida.dense);
      steps_since_output = 0;
    }
    if (flag != IDA_ROOT_RETURN || next == outputs) continue;

    // a cable reached zero tension or was stretched: change the taut sets
    check("IDAGetRootInfo", IDAGetRootInfo(ida.mem, found.data()));
    Eigen::Map<VectorX> state(ida.y_data(), n);
    const std::vector<int> before = taut_;
    update_targets(t_reached);
    const VectorX qs = state.head(nq), vs = state.segment(nq, nq);
    if (!switch_taut_sets(found, state.tail(nc), qs, vs, vdot, T))
      fail("no taut set is consistent after a switch at t = " + std::to_string(t_reached), t_reached,
           "NO_PHYSICAL_TAUT_SET");
    // a cable drawn taut snaps to its commanded rate (impulsive tension), then v' and T follow
    bool taken_up = false;
    for (int k = 0; k < S; ++k) taken_up |= (taut_[k] & ~before[k]) != 0;
    VectorX v_after = vs;
    if (taken_up) {
      MatrixX impulse;
      if (!dae_.impact(targets_, taut_, qs, v_after, impulse) ||
          !dae_.consistent_rates(&targets_, taut_, qs, v_after, vdot, T))
        fail("the cables drawn taut at t = " + std::to_string(t_reached) + " cannot be held", t_reached,
             "NO_PHYSICAL_TAUT_SET");
      state.segment(nq, nq) = v_after;
    }
    for (int k = 0; k < S; ++k)
      if (taut_[k] != before[k]) {
        bool released = false;
        for (int j = 0; j < kCablesPerSegment; ++j) released |= found[kCablesPerSegment * k + j] && (before[k] >> j & 1);
        res.events.push_back({t_reached, k, before[k], taut_[k], released ? "tension" : "stretch"});
      }
    if (static_cast<int>(res.events.size()) > options_.max_events)
      fail("more than " + std::to_string(options_.max_events) + " switches (chattering)", t_reached,
           "TOO_MANY_EVENTS");
    state.tail(nc) = Eigen::Map<const VectorX>(T.data(), nc);
    Eigen::Map<VectorX> rates(ida.yp_data(), n);
    rates.head(nq) = v_after;
    rates.segment(nq, nq) = vdot;
    rates.tail(nc).setZero();
    add_stats();
    // restart a thousandth of the step size reached: the switch excites the tail's fast
    // modes (joint damping on light links, ~1e3 1/s), which a first step near the old one
    // meets with a run of error-test failures; from there IDA doubles its way back up
    double h_last = 0.0;
    check("IDAGetLastStep", IDAGetLastStep(ida.mem, &h_last));
    check("IDAReInit", IDAReInit(ida.mem, t_reached, ida.y, ida.yp));
    jacobian_step_ = reformed_step_ = -1;  // a new taut set: a new Jacobian
    if (h_last > 0.0) check("IDASetInitStep", IDASetInitStep(ida.mem, 1e-3 * h_last));
  }
  add_stats();
  return res;
}

}  // namespace usrt
