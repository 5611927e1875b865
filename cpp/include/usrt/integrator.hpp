// Integration of the dynamic model with SUNDIALS IDA (BDF, dense linear solver with the
// analytic Jacobian of DaeModel). Tension switching: a root function per cable -- the
// tension of a taut one, delta_des - delta of a slack one; when a taut cable's tension
// reaches zero it goes slack and, in a pair, the follower takes over (MODEL.md section
// 5); when a slack cable would be stretched it becomes taut. At each switch the
// integrator restarts from consistent v' and T. Output is IDA's interpolant at the
// requested times.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "usrt/dynamics.hpp"
#include "usrt/trajectory.hpp"

namespace usrt {

struct IdaHandles;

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

struct SimulationStats {
  long steps = 0, residual_evals = 0, jacobian_evals = 0, nonlinear_iterations = 0, error_test_failures = 0,
       nonlinear_failures = 0;
  long matrix_setups = 0;  // Newton matrices factored: fresh Jacobians and ones re-formed for a new cj
};

struct SimulationResult {
  VectorX t;                  // outputs x 1
  MatrixX q, v;               // outputs x nq
  MatrixX T, delta;           // outputs x 3 n_segments, [segment][cable]; T = 0 on slack cables
  Eigen::MatrixXi taut;       // outputs x n_segments masks
  std::vector<SwitchEvent> events;
  SimulationStats stats;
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

class Simulator {
 public:
  explicit Simulator(const TailModel& model, SimulationOptions options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Prescribed motion. Without q0 the run starts from the static solution at the first
  // output time (v0 = 0 unless given); with q0 (and v0) from that state, the taut sets
  // chosen so that their tensions are >= 0.
  SimulationResult simulate(const Trajectory& trajectory, const VectorX& t_out, const VectorX* q0 = nullptr,
                            const VectorX* v0 = nullptr);

  // Called after each output time with (outputs done, outputs in all).
  void set_progress(std::function<void(int, int)> progress) { progress_ = std::move(progress); }

  // No cables: the tail moves under gravity, springs, damping and stops alone.
  SimulationResult simulate_passive(const VectorX& q0, const VectorX& v0, const VectorX& t_out);

  // used by the IDA callbacks
  struct Callbacks;

 private:
  SimulationResult run(const Trajectory* trajectory, const VectorX& t_out, VectorX q0, VectorX v0,
                       std::vector<int> taut);
  void update_targets(double t);
  const MatrixX& desired_displacements(double t);  // delta_des at t
  std::vector<int> choose_taut(const VectorX& q, const VectorX& v);
  // after roots `found`: the next taut sets (taut_), with consistent v' and T; false if none
  bool switch_taut_sets(const std::vector<int>& found, const Eigen::Ref<const VectorX>& tensions, const VectorX& q,
                        const VectorX& v, VectorX& vdot, MatrixX& T);

  const TailModel& model_;
  SimulationOptions options_;
  DaeModel dae_;
  TailData traj_data_;
  const Trajectory* trajectory_ = nullptr;
  CableTargets targets_;
  double targets_time_ = 0;  // time of targets_ (NaN: none yet)
  CableTargets root_targets_;  // delta_des only, at root_targets_time_
  double root_targets_time_ = 0;
  std::vector<int> taut_;
  std::vector<int> slack_;  // the complement of taut_, for the root functions
  VectorX y_, yp_, F_;
  IdaHandles* ida_ = nullptr;
  std::function<void(int, int)> progress_;
  // Jacobian reuse: dF/dy is kept for up to kJacobianReuseSteps steps (on the reference
  // sweep 20 gives the fewest steps and residuals, 1164 and 1425, with 56 fresh Jacobians);
  // IDA's step count at the last fresh Jacobian and at the last re-formed matrix (-1: none
  // since the last (re)initialisation), and re-formed matrices not yet taken out of IDA's count
  static constexpr long kJacobianReuseSteps = 20;
  long jacobian_step_ = -1, reformed_step_ = -1, reformed_ = 0;
};

}  // namespace usrt
