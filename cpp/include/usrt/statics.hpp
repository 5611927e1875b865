// Static model (docs/model.md section 5): unknowns q and the tensions of the taut cables;
// equations the static joint rows and delta_{j,k}(q) = delta_des for the taut cables.
// In the usual case two cables of a segment are taut (the tensioned pair, T >= 0) and
// the third follows: its motor pays out to whatever the shape gives. Where no pair can
// hold without a pushing cable, the segment hangs on one cable or on none; then the
// slack cables must not be stretched, delta(q) <= delta_des. The solver chooses the
// taut set of each segment so that these hold (taut_sets.hpp), by Newton with the analytic
// Jacobian, a step limit and Armijo backtracking; the factored Jacobian is kept (chord steps,
// also into the next solve with the same taut sets) while each step cuts the residual
// fourfold. An unconverged solve reports its status and
// residual and returns NaN, never its last iterate. On a tilted base (docs/model.md section 8) the
// solver sees gravity's direction in the base frame, g_b; a base that moves has no static
// solution and is refused. With cable friction (docs/model.md section 10) the joint rows use
// the chord tensions at the commanded cable rates delta_rate (none: still cables, the
// frictionless distribution); T stays the tie-off tension.
#pragma once

#include <Eigen/LU>
#include <limits>
#include <string>
#include <vector>

#include "usrt/body_wrench.hpp"
#include "usrt/model.hpp"
#include "usrt/taut_sets.hpp"

namespace usrt {

struct StaticOptions {
  double tolerance = 1e-10;         // max |residual|: N m on joint rows, m on cable rows
  int max_iterations = 50;          // Newton iterations per pair choice
  double tension_tolerance = 1e-9;  // N: a tension >= -this counts as non-negative
  double max_step = 0.25;           // rad: largest angle change of one Newton step
  double slack_tolerance = 1e-6;    // m: a slack cable of a segment with < 2 taut may be this much
                                    // longer than commanded
  void validate() const;
};

enum class StaticStatus { converged, max_iterations, line_search_failed, singular_jacobian, no_physical_set };
const char* to_string(StaticStatus s);

struct StaticResult {
  VectorX q;                  // nq; NaN unless converged
  MatrixX T;                  // 3 x n_segments, N; 0 for slack cables; NaN unless converged
  MatrixX motor_tensions;     // 3 x n_segments, N, at the motors (= T without cable friction)
  MatrixX delta;              // 3 x n_segments geometric displacements at q; NaN unless converged
  MatrixX stretch;            // 3 x n_segments delta(q) - delta_des (> 0: longer than commanded)
  double follower_stretch = 0;  // largest stretch of a pair's follower (paid out by its motor)
  TautSets taut;              // per segment, the taut set (bit mask); empty for the unloaded model
  bool converged = false;
  StaticStatus status = StaticStatus::max_iterations;
  int iterations = 0;         // Newton iterations, summed over the taut sets tried
  int taut_choices = 0;       // combinations of taut sets tried
  double residual = 0;        // max |residual| at the answer (or of the best failed attempt)
  std::string message;
  bool physical = false;      // converged, taut T >= 0, and (segments with < 2 taut) slack not stretched
  Wrench body_wrench = Wrench::Constant(std::numeric_limits<double>::quiet_NaN());  // on the base at q (body_wrench.hpp)
};

// A static trajectory: one row per step (tensions as 3 n_segments, [segment][cable]).
struct StaticTrajectory {
  MatrixX q;                        // steps x nq
  MatrixX T;                        // steps x 3 n_segments
  MatrixX motor_T;                  // steps x 3 n_segments, at the motors
  Eigen::MatrixXi taut;             // steps x n_segments taut-set masks (-1 on failed steps)
  std::vector<StaticStatus> status; // per step
  Eigen::VectorXi iterations;
  VectorX residual;
  MatrixX body_wrench;              // steps x 6, the tail's wrench on the base (body_wrench.hpp)
  int failed_steps = 0;
};

class StaticSolver {
 public:
  explicit StaticSolver(const TailModel& model, StaticOptions options = {});

  // delta_des: 3 x n_segments. q0 (nq) and T0 (3 x n_segments) are the warm start.
  // With taut0 (per segment masks), the search starts there and moves to neighbouring
  // sets as tensions or slack demand (continuation along a trajectory), then to the
  // nearest others. Without it, the choices are solved in the search order (taut_sets.hpp):
  // of the all-pairs ones ahead of the first with a segment on one cable or none, the
  // physical one whose followers are least stretched is kept; failing that, the first
  // physical choice. All three taut is outside the model and only solved by solve_fixed.
  // delta_rate (3 x n_segments, m/s): the commanded cable rates, for cable friction.
  StaticResult solve(const Eigen::Ref<const MatrixX>& delta_des, const VectorX* q0 = nullptr,
                     const MatrixX* T0 = nullptr, const std::vector<int>* taut0 = nullptr,
                     const MatrixX* delta_rate = nullptr);

  // Only the given taut sets: no switching; result.physical says whether they hold.
  StaticResult solve_fixed(const Eigen::Ref<const MatrixX>& delta_des, const std::vector<int>& taut,
                           const VectorX* q0 = nullptr, const MatrixX* T0 = nullptr,
                           const MatrixX* delta_rate = nullptr);

  // All tensions zero, no cable constraints: the 2n joint rows in q.
  StaticResult solve_unloaded(const VectorX* q0 = nullptr);

  // Step-by-step, each step warm-started from the last converged one. delta_seq: steps x
  // 3 n_segments, row layout [segment][cable]. q0, T0 and taut0 warm-start the first step
  // (to continue an earlier trajectory); without taut0 the first step searches. rate_seq
  // (steps x 3 n_segments, like delta_seq): the commanded cable rates, for cable friction.
  StaticTrajectory solve_trajectory(const Eigen::Ref<const MatrixX>& delta_seq, const VectorX* q0 = nullptr,
                                    const MatrixX* T0 = nullptr, const std::vector<int>* taut0 = nullptr,
                                    const Eigen::Ref<const MatrixX>* rate_seq = nullptr);

  // The base the tail stands on: its gravity g_b (a tilted base). Throws std::invalid_argument
  // unless it is still (no angular velocity, angular acceleration or acceleration).
  void set_base(const BaseState& base);
  const BaseState& base() const { return data_.base; }

  const StaticOptions& options() const { return options_; }
  void set_options(const StaticOptions& options) {
    options.validate();
    options_ = options;
  }

 private:
  struct Attempt;
  struct Search;
  StaticResult attempt(Search& search, const TautSets& taut);
  StaticResult search_all(Search& search);
  StaticResult search_from(Search& search, const TautSets& taut0);
  Attempt newton(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& taut, const VectorX& q0,
                 const MatrixX* T0);
  void evaluate(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& taut, const VectorX& x,
                bool with_jacobian);
  StaticResult finish(const Attempt& a, const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& taut);

  const TailModel& model_;
  StaticOptions options_;
  TailData data_;
  // workspace, sized once
  MatrixX T_, dfdq_, jac_, Jf_;
  const MatrixX* rate_ = nullptr;  // the commanded cable rates of the solve under way
  VectorX F_, forces_, row_;
  Eigen::PartialPivLU<MatrixX> lu_;  // the last Jacobian factored, kept for chord steps
  TautSets lu_taut_;                 // the taut sets it was factored for
  bool lu_loaded_ = false;           // ... with cable rows (not the unloaded model)
  bool lu_taut_valid_ = false;       // ... and it is not singular
  // with cable friction: the sliding directions it was factored at, and how far a change of
  // them moves the joint rows (mu times each cable's wrap from disk 1 to its tie-off)
  MatrixX lu_sliding_, lu_wrap_;
  bool sliding_turned() const;
  std::vector<TautSets> search_order_;  // every combination of taut sets, in the search order
  std::vector<char> tried_;             // per taut_set_index, during one solve
};

}  // namespace usrt
