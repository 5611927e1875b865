// The dynamic model (dynamics.hpp) integrated by IDA (ida_integrator.hpp), with tension
// switching: a root function per cable -- the tension of a taut one, delta_des - delta of a
// slack one; when a taut cable's tension reaches zero it goes slack and, in a pair, the
// follower takes over (docs/model.md section 5); when a slack cable would be stretched it becomes
// taut. At each switch the integrator restarts from consistent v' and T. Output is IDA's
// interpolant at the requested times, with the body wrench (body_wrench.hpp) at each: one
// kinematic and Newton-Euler pass at the interpolated (q, v, v'). The tail stands on the
// fixed, level base, on a base whose motion is prescribed, or on a floating body (Mount).
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "usrt/base_motion.hpp"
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

// How the tail is carried (docs/model.md section 8): the fixed, level base when both are null; a
// base moving as prescribed (its time range covering the run); or a floating body starting
// from body_state. Neither is copied: they outlive the run.
struct Mount {
  const BaseMotion* base = nullptr;
  const Body* body = nullptr;
  BodyState body_state;
};

struct SimulationResult {
  VectorX t;                  // outputs x 1
  MatrixX q, v, vdot;         // outputs x nq
  MatrixX T, delta;           // outputs x 3 n_segments, [segment][cable]; T = 0 on slack cables
  MatrixX motor_T;            // outputs x 3 n_segments, N, at the motors (= T without cable friction)
  Eigen::MatrixXi taut;       // outputs x n_segments masks
  MatrixX body_wrench;        // outputs x 6, the tail's [F_b; M_b] on the body (body_wrench.hpp)
  // the body's (or the moving base's) pose and twist, BodyState's conventions: outputs x 3,
  // x 4 (w x y z), x 3, x 3; no rows on the fixed base
  MatrixX body_position, body_orientation, body_velocity, body_angular_velocity;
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
  // On a moving base or a floating body the static start sees gravity in the base's
  // orientation at t_out[0] (the tail held still, then the motion starts or the body is let go).
  SimulationResult simulate(const Trajectory& trajectory, const VectorX& t_out, const VectorX* q0 = nullptr,
                            const VectorX* v0 = nullptr, const Mount& mount = {});

  // Called after each output time with (outputs done, outputs in all).
  void set_progress(std::function<void(int, int)> progress) { progress_ = std::move(progress); }

  // No cables: the tail moves under gravity, springs, damping and stops alone.
  SimulationResult simulate_passive(const VectorX& q0, const VectorX& v0, const VectorX& t_out, const Mount& mount = {});

 private:
  // DaeSystem, for IDA
  void residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) override;
  void jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> J) override;
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> J) override;
  void roots(double t, const Eigen::Ref<const VectorX>& y, double* g) override;

  SimulationResult run(const Trajectory* trajectory, const VectorX& t_out, VectorX q0, VectorX v0, TautSets taut);
  // the mount checked against the run's times and taken (the body's unknowns added)
  void mount(const Mount& mount, double t_begin, double t_end);
  // the base's gravity at t: what a static start sees
  BaseState start_gravity(double t) const;
  void update_base(double t);
  void record(SimulationResult& res, int i, double t, const Eigen::Ref<const VectorX>& state,
              const Eigen::Ref<const VectorX>& rates);
  // at a root at t: the next taut sets, the state made consistent with them (an impact when a
  // cable is drawn taut) and the switches added to res.events; throws SimulationError if none holds
  void switch_at_root(SimulationResult& res, double t);
  [[noreturn]] void fail(SimulationResult& res, const std::string& what, double t, const std::string& flag);
  void update_targets(double t);
  const MatrixX& desired_displacements(double t);  // delta_des at t
  const MatrixX& displacements(const Eigen::Ref<const VectorX>& q, const TautSets* wanted = nullptr);
  // y of (q, v) and the body's starting state (the rest zero)
  VectorX initial_state(const VectorX& q, const VectorX& v) const;
  void normalise_body(VectorX& y) const;  // its quaternion back to unit length (at a restart)
  TautSets choose_taut(const VectorX& y);
  // after roots `found`: the next taut sets (taut_), with y (the velocity after the impact of
  // the cables they draw taut, the tensions) and yp consistent; false if none
  bool switch_taut_sets(const std::vector<int>& found, VectorX& y, VectorX& yp);
  // where no set of that search holds: the complementarity of the switch, an impact set and
  // the taut sets within it (simulator.cpp); the same outputs
  bool complementary_switch(const std::vector<int>& found, VectorX& y, VectorX& yp);
  // The block solves of one switch from its state y: `after`, y after the impact of the
  // cables in `set` (y itself where none), and `out`, y after the impact of `impact` made
  // consistent with `taut` (DaeModel::impact, consistent_state). Each is solved once a switch
  // -- its passes meet the same candidates again -- and kept in switch_solves_ until the next
  // switch starts.
  bool impacted(const VectorX& y, const TautSets& set, VectorX& after, MatrixX& impulse);
  bool consistent_after(const VectorX& y, const TautSets& impact, const TautSets& taut, VectorX& out, VectorX& rates);

  const TailModel& model_;
  SimulationOptions options_;
  DaeModel dae_;
  TailData traj_data_;   // the kinematic map of the targets
  TailData root_data_;   // delta(q) for the root functions and the outputs
  TailData output_data_;  // the outputs' kinematics and Newton-Euler pass
  MatrixX root_delta_;
  MatrixX output_motor_;  // an output's motor tensions
  MatrixX released_rate_, released_accel_;  // the cables' rates in switch_taut_sets
  Mount mount_;
  double base_time_ = 0;  // time of the base motion in dae_ (NaN: none yet)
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
  // m/s^2: how far a released cable's stabilised row may fall below zero
  static constexpr double kReleaseTolerance = 1e-6;
  // of the largest impulse, cable rate or tension: how far the switch's complementarity may
  // miss zero (the block solves' rounding)
  static constexpr double kRelativeTolerance = 1e-8;
  // this switch's solves: the impact's and the taut sets' taut_set_index (taut -1: the
  // impact alone), whether it solved, and its y, y' and impulse
  struct SwitchSolve {
    int impact, taut;
    bool ok;
    VectorX y, yp;
    MatrixX impulse;
  };
  std::vector<SwitchSolve> switch_solves_;
  // the sets a failed switch tried, each with the first condition it violates (the error's text)
  std::vector<std::string> tried_;
  static constexpr std::size_t kTriedReported = 12;
};

}  // namespace usrt
