// The dynamic model (dynamics.hpp) integrated by IDA (ida_integrator.hpp), with tension
// switching: a root function per cable -- the tension of a taut one, delta_des - delta of a
// slack one; when a taut cable's tension reaches zero it goes slack and, in a pair, the
// follower takes over (docs/model.md section 5); when a slack cable would be stretched it becomes
// taut. At each switch the integrator restarts from consistent v' and T. Output is IDA's
// interpolant at the requested times.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "usrt/dynamics.hpp"
#include "usrt/ida_integrator.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

struct SimulationOptions {
  double rtol = 1e-6;
  double atol = 1e-8;
  long max_steps = 500000;           // IDA steps between two output times
  int max_events = 10000;            // switches in one run
  double tension_tolerance = 1e-9;   // N: a taut cable is released below -this
  double slack_tolerance = 1e-9;     // m: a slack cable is taken up when stretched more than this
  void validate() const;
};

struct SwitchEvent {
  double t;
  int segment;      // 0-based
  int from, to;     // taut-set masks
  std::string reason;  // "tension" (a taut cable went slack) or "stretch" (a slack one was stretched)
};

struct SimulationResult {
  VectorX t;                  // outputs x 1
  MatrixX q, v;               // outputs x nq
  MatrixX T, delta;           // outputs x 3 n_segments, [segment][cable]; T = 0 on slack cables
  MatrixX motor_T;            // outputs x 3 n_segments, N, at the motors (= T without cable friction)
  Eigen::MatrixXi taut;       // outputs x n_segments masks
  std::vector<SwitchEvent> events;
  IntegratorStats stats;
  int outputs = 0;            // rows filled (all of them unless the run failed)
};

// A failed run: where, IDA's flag name, and what was computed up to there.
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, double t, std::string flag, SimulationResult partial)
      : std::runtime_error(what), t(t), flag(std::move(flag)), partial(std::move(partial)) {}
  double t;
  std::string flag;
  SimulationResult partial;
};

class Simulator : private DaeSystem {
 public:
  explicit Simulator(const TailModel& model, SimulationOptions options = {});
  ~Simulator() override;
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Prescribed motion. Without q0 the run starts from the static solution at the first
  // output time (v0 = 0 unless given); with q0 (and v0) from that state, the first taut sets
  // in the search order (taut_sets.hpp) whose tensions are >= 0.
  SimulationResult simulate(const Trajectory& trajectory, const VectorX& t_out, const VectorX* q0 = nullptr,
                            const VectorX* v0 = nullptr);

  // Called after each output time with (outputs done, outputs in all).
  void set_progress(std::function<void(int, int)> progress) { progress_ = std::move(progress); }

  // No cables: the tail moves under gravity, springs, damping and stops alone.
  SimulationResult simulate_passive(const VectorX& q0, const VectorX& v0, const VectorX& t_out);

 private:
  // DaeSystem, for IDA
  void residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) override;
  void jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> J) override;
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> J) override;
  void roots(double t, const Eigen::Ref<const VectorX>& y, double* g) override;

  SimulationResult run(const Trajectory* trajectory, const VectorX& t_out, VectorX q0, VectorX v0, TautSets taut);
  void record(SimulationResult& res, int i, const Eigen::Ref<const VectorX>& state);
  // at a root at t: the next taut sets, the state made consistent with them (an impact when a
  // cable is drawn taut) and the switches added to res.events; throws SimulationError if none holds
  void switch_at_root(SimulationResult& res, double t);
  [[noreturn]] void fail(SimulationResult& res, const std::string& what, double t, const std::string& flag);
  void update_targets(double t);
  const MatrixX& desired_displacements(double t);  // delta_des at t
  const MatrixX& displacements(const Eigen::Ref<const VectorX>& q, const TautSets* wanted = nullptr);
  TautSets choose_taut(const VectorX& q, const VectorX& v);
  // after roots `found`: the next taut sets (taut_), with consistent v' and T; false if none
  bool switch_taut_sets(const std::vector<int>& found, const Eigen::Ref<const VectorX>& tensions, const VectorX& q,
                        const VectorX& v, VectorX& vdot, MatrixX& T);

  const TailModel& model_;
  SimulationOptions options_;
  DaeModel dae_;
  TailData traj_data_;   // the kinematic map of the targets
  TailData root_data_;   // delta(q) for the root functions and the outputs
  MatrixX root_delta_;
  const Trajectory* trajectory_ = nullptr;
  CableTargets targets_;
  double targets_time_ = 0;  // time of targets_ (NaN: none yet)
  CableTargets root_targets_;  // delta_des only, at root_targets_time_
  double root_targets_time_ = 0;
  TautSets taut_;
  TautSets slack_;  // the complement of taut_, for the root functions
  std::unique_ptr<IdaIntegrator> ida_;
  std::function<void(int, int)> progress_;
  // Jacobian reuse: dF/dy is kept for up to this many steps (IdaSettings::jacobian_reuse_steps;
  // on the reference sweep of benchmarks/run.py 20 gives the fewest steps and residuals)
  static constexpr long kJacobianReuseSteps = 20;
};

}  // namespace usrt
