// Inverse statics (docs/model.md section 9): the static shape, tensions and
// cable displacements whose task quantities (task_kinematics.hpp) meet a target.
//
// The unknowns are x = (q, the taut cables' tensions); the taut cables' displacements are
// whatever the shape gives, and so are the followers' (their motors pay out to it). The
// static rows F(q, T) = 0 (static_curvature.hpp: within the stops) are constraints. The
// feasible set is bounded by the tensions, T >= 0 with at most two taut cables a segment
// (taut_sets.hpp), and by the stops, beta_i <= beta_lim: the workspace is what the static
// model reaches with every joint within its stop. Both bounds are handled as an active set:
// a working set (the taut sets, the joints held at beta_lim) turns them into equalities, a
// Newton iteration solves the working set's KKT system, and its answer's signs say which
// bound to release or engage next (a pushing cable hands over to its follower or is released,
// a slack cable the Lagrangian wants taut is taken up, a joint past its stop is held at it, a
// stop whose multiplier pulls it inwards is released).
//
// Three problems, one machinery (L = f + lambda^T F + mu^T e + nu^T (beta_s - beta_lim)):
// - directions (z_k = t_k, two rows a segment in the tangent plane of t_k): square with two
//   pairs, no objective; a plain Newton iteration on [F; e];
// - tip (d_n = p, three rows): one degree of freedom left, given to f = sum T^2 / 2 over the
//   taut cables (the tension effort); Newton on the KKT system with the exact Hessian of L;
// - out of reach (the working set cannot hold the target within the bounds): the bounded
//   least-squares problem, f = |d_n - p|^2 / 2 (m^2) or f = sum_k psi_k^2 / 2 (rad^2, psi_k the
//   angle between z_k and t_k) subject to F = 0 and the same bounds: the nearest reachable
//   task quantity, flagged unreachable, with its residual (m or rad). A least-squares answer
//   whose residual vanishes (to reach_tolerance) is reachable after all, and the target
//   problem is solved from it.
// Before the Newton iteration, a Levenberg-Marquardt walk in the taut cables' displacements,
// every iterate a forward static solve (which switches taut sets as it must), brings the
// shape near the target. A solve without a warm start does so from the workspace samples
// nearest the target (drawn once per solver) and keeps the best answer; with q0, from the
// static shape of q0's displacements; a trajectory step, from the last step's answer, goes
// straight to the Newton iteration. Derivatives of the answer in the target follow from the
// implicit function theorem on the final KKT system. Along a trajectory they are the
// predictor: a step starts from the last answers of the same working set extrapolated along
// the path (or the last answer moved along its tangent) and corrects by chord iterations with
// the KKT matrix factored at an earlier answer (factored again at the iterate when the chord
// slows), and the full step above takes over where a bound or a multiplier asks for another
// working set or the chord does not contract. An unconverged solve reports its status
// and returns NaN, never its last iterate. On a tilted base (docs/model.md section 8) every
// static row, forward solve and workspace sample sees gravity in the base frame, g_b.
#pragma once

#include <Eigen/LU>
#include <Eigen/QR>
#include <string>
#include <vector>

#include "usrt/model.hpp"
#include "usrt/statics.hpp"
#include "usrt/taut_sets.hpp"
#include "usrt/workspace.hpp"

namespace usrt {

struct TaskOptions {
  double tolerance = 1e-10;             // max |row|: N m on joint rows, m on tip rows, rad on direction rows
  double optimality_tolerance = 1e-9;   // stationarity, relative to the size of the objective's gradient
  int max_iterations = 50;              // Newton iterations per working set
  double max_step = 0.25;               // rad: largest angle change of one Newton step
  double tension_tolerance = 1e-9;      // N: a taut tension >= -this counts as non-negative
  double stop_tolerance = 1e-12;        // rad: a bend up to beta_lim + this is within its stop
  double reach_tolerance = 1e-9;        // m or rad: a least-squares residual up to this is reachable
  int max_working_sets = 40;            // working sets tried per solve
  void validate() const;
};

enum class TaskKind { tip, directions };

enum class TaskStatus { converged, unreachable, max_iterations, line_search_failed, singular_jacobian, no_feasible_set };
const char* to_string(TaskStatus s);

struct TaskResult {
  VectorX q;                  // nq, rad; NaN unless converged
  MatrixX T;                  // 3 x n_segments, N; 0 for slack cables
  MatrixX delta;              // 3 x n_segments, m: delta(q), the followers' included (paid out to the shape)
  MatrixX achieved;           // the task quantity at q: tip 3 x 1 (m), directions 3 x n_segments
  TautSets taut;              // per segment, the taut set (bit mask)
  std::vector<int> stops;     // joints (1..n) held at beta_lim
  bool converged = false;     // an answer: reachable, or the nearest reachable one
  bool reachable = false;
  TaskStatus status = TaskStatus::max_iterations;
  double residual = 0;        // |d_n - p| (m) or sqrt(sum_k psi_k^2) (rad)
  double effort = 0;          // sum T^2, N^2
  int iterations = 0;         // Newton iterations, summed over the working sets and the path
  int working_sets = 0;       // working sets solved
  // d(answer)/d(target), target flattened (tip: 3; directions: 3 n_segments, segment by segment;
  // a direction's radial part changes nothing); empty unless converged
  MatrixX dq_dtarget;         // nq x m
  MatrixX ddelta_dtarget;     // 3 n_segments x m, rows delta.T.ravel() order
  MatrixX dT_dtarget;         // 3 n_segments x m
  std::string message;
};

// Per step; rows of T and delta [segment][cable] (3 n_segments), achieved 3 (tip) or
// 3 n_segments (directions, segment by segment). NaN on failed steps.
struct TaskTrajectory {
  MatrixX q, T, delta, achieved;
  Eigen::MatrixXi taut;              // steps x n_segments masks (-1 on failed steps)
  Eigen::MatrixXi stops;             // steps x n: 1 where the joint is held at its stop
  std::vector<TaskStatus> status;
  Eigen::VectorXi iterations;
  VectorX residual;
  int failed_steps = 0, unreachable_steps = 0;
};

class TaskSolver {
 public:
  explicit TaskSolver(const TailModel& model, TaskOptions options = {});

  // target: tip 3 x 1 (m); directions 3 x n_segments (unit vectors z_k of each segment's end).
  // q0: start from the static shape of delta(q0) (else the unloaded shape).
  TaskResult solve(TaskKind kind, const Eigen::Ref<const MatrixX>& target, const VectorX* q0 = nullptr);

  // targets: steps x 3 (tip) or steps x 3 n_segments (directions, segment by segment), each
  // step warm-started from the last converged one (a step that fails warm is reached along a
  // path from there); q0 as in solve for the first step.
  TaskTrajectory solve_trajectory(TaskKind kind, const Eigen::Ref<const MatrixX>& targets, const VectorX* q0 = nullptr);

  // The base the tail stands on: its gravity g_b (a tilted base), as StaticSolver::set_base,
  // which refuses one that moves. The workspace samples a cold solve starts from are drawn
  // again on a base of another gravity.
  void set_base(const BaseState& base);
  const BaseState& base() const { return data_.base; }

  const TaskOptions& options() const { return options_; }
  void set_options(const TaskOptions& options) {
    options.validate();
    options_ = options;
    chord_valid_ = false;
  }

 private:
  struct Problem;
  struct State;
  struct Attempt;
  enum class Outcome { solved, infeasible, failed };

  void check_target(TaskKind kind, const Eigen::Ref<const MatrixX>& target) const;
  Problem problem(TaskKind kind, const Eigen::Ref<const MatrixX>& target, bool constrained) const;
  State blank_state() const;
  State start_state(const VectorX* q0);
  void task_quantity(TaskKind kind, const VectorX& q, MatrixX& out);
  bool solve_cold(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& state, TaskResult& out);
  bool solve_step(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& state, TaskResult& out);
  bool reach(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& state, TaskResult& out);
  bool approach(TaskKind kind, const Eigen::Ref<const MatrixX>& target, State& state, TaskResult& out);
  double task_distance(TaskKind kind, const MatrixX& achieved, const Eigen::Ref<const MatrixX>& target) const;
  Outcome active_set(const Problem& pb, State& state, TaskResult& out);
  Attempt newton(const Problem& pb, State& state);
  bool sqp_step(int nx, int m, const VectorX& y, VectorX& dx, VectorX& y_new);
  double objective_scale(const Problem& pb) const;
  bool descend(const Problem& pb, State& state);
  double objective(const Problem& pb, const State& state);
  double least_squares_tension(const Problem& pb) const;
  int evaluate(const Problem& pb, const State& state, const VectorX& z, bool with_matrix);
  // data_ at q through `stages` (stage::angles, kinematics or position)
  void pass_at(const VectorX& q, unsigned stages);
  void pack(const Problem& pb, const State& state, VectorX& z) const;
  void unpack(const Problem& pb, State& state, const VectorX& z) const;
  void estimate_multipliers(const Problem& pb, State& state);
  bool admissible(const Problem& pb, const TautSets& taut, int stops) const;
  void finish(const Problem& pb, const State& state, TaskResult& out);
  void derivatives(const Problem& pb, const State& state, TaskResult& out);
  MatrixX target_derivative(const Problem& pb, const State& state, int N);
  void row_scales(const Problem& pb, int nx, int N);
  void prime_chord(const Problem& pb, const State& state);
  void factor_chord(const Problem& pb, const State& state, const VectorX& z);
  bool within_bounds(const Problem& pb, const State& state);
  void predict(const Eigen::Ref<const VectorX>& target, const Eigen::Ref<const VectorX>& previous, VectorX& z);
  void remember(const Problem& pb, const State& state, const Eigen::Ref<const MatrixX>& target);
  bool continue_step(TaskKind kind, const Eigen::Ref<const MatrixX>& target, const MatrixX& previous, State& state,
                     State& trial, TaskResult& out);

  static constexpr int kSeedRays = 96, kSeedPointsPerRay = 4, kSeedStarts = 4;
  // chord steps of a path step before the full step takes over; more than kRefactorAfter
  // factor the KKT matrix again at the answer
  static constexpr int kChordIterations = 6, kRefactorAfter = 3;
  // answers of one working set a path step extrapolates from
  static constexpr int kPathPoints = 5;

  const TailModel& model_;
  TaskOptions options_;
  TailData data_;
  StaticSolver statics_;
  // workspace, sized once
  MatrixX T_, K_, M_, D_, Z_;
  VectorX F_, R_, row_, lambda_, natural_, tol_;
  double moment0_ = 1, angle0_ = 1, tension0_ = 1, length0_ = 1;  // N m, rad, N, m: the rows' natural sizes
  Eigen::PartialPivLU<MatrixX> lu_;
  Eigen::HouseholderQR<MatrixX> qr_;
  double f_ = 0;  // the objective at the last evaluation
  bool at_answer_ = false;  // R_ and M_ hold the converged answer of the last newton (no evaluation since)
  // path continuation (solve_trajectory): the KKT matrix of an earlier answer, factored, with
  // that answer's tangent d z / d target, its working set and row tolerances
  Eigen::PartialPivLU<MatrixX> chord_lu_;
  MatrixX chord_tangent_;
  VectorX chord_tol_;
  VectorX chord_z_, chord_step_, miss_, packed_;  // a path step's iterate, chord step, target miss, packed answer
  TaskKind chord_kind_ = TaskKind::tip;
  TautSets chord_taut_;
  int chord_stops_ = 0;
  bool chord_valid_ = false;
  VectorX path_z_[kPathPoints], path_p_[kPathPoints];  // the last answers of one working set (packed) and their targets
  TautSets path_taut_;
  int path_stops_ = 0, path_count_ = 0;
  std::vector<WorkspaceSample> seeds_;  // the starts of a solve without a warm start, drawn once
  bool seeded_ = false;
};

}  // namespace usrt
