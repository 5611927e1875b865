// Static model (MODEL.md section 5): unknowns q and the tensions of the two tensioned
// cables of each segment; equations the static joint rows and delta_{j,k}(q) = delta_des
// for the tensioned cables. Newton with the analytic Jacobian, step limit and Armijo
// backtracking; the tensioned pairs are chosen so that every tension is >= 0.
// An unconverged solve reports its status and residual and returns NaN, never its
// last iterate.
#pragma once

#include <Eigen/LU>
#include <string>
#include <vector>

#include "usrt/model.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

struct StaticOptions {
  double tolerance = 1e-10;         // max |residual|: N m on joint rows, m on cable rows
  int max_iterations = 50;          // Newton iterations per pair choice
  double tension_tolerance = 1e-9;  // N: a tension >= -this counts as non-negative
  double max_step = 0.25;           // rad: largest angle change of one Newton step
  void validate() const;
};

enum class StaticStatus { converged, max_iterations, line_search_failed, singular_jacobian, no_physical_pairs };
const char* to_string(StaticStatus s);

struct StaticResult {
  VectorX q;                  // nq; NaN unless converged
  MatrixX T;                  // 3 x n_segments, N; follower entries 0; NaN unless converged
  MatrixX delta;              // 3 x n_segments geometric displacements at q; NaN unless converged
  std::vector<int> follower;  // per segment, the slack cable (0-based); empty for the unloaded model
  VectorX follower_stretch;   // per segment, delta_f(q) - delta_des_f (> 0: longer than commanded)
  bool converged = false;
  StaticStatus status = StaticStatus::max_iterations;
  int iterations = 0;         // Newton iterations, summed over the pair choices tried
  int pair_choices = 0;       // pair combinations tried
  double residual = 0;        // max |residual| at the answer (or of the best failed attempt)
  std::string message;
  bool physical = false;      // converged with every tension >= -tension_tolerance
};

// A static trajectory: one row per step (tensions as 3 n_segments, [segment][cable]).
struct StaticTrajectory {
  MatrixX q;                        // steps x nq
  MatrixX T;                        // steps x 3 n_segments
  Eigen::MatrixXi follower;         // steps x n_segments
  std::vector<StaticStatus> status; // per step
  Eigen::VectorXi iterations;
  VectorX residual;
  int failed_steps = 0;
};

class StaticSolver {
 public:
  explicit StaticSolver(const TailModel& model, StaticOptions options = {});

  // delta_des: 3 x n_segments. q0 (nq) and T0 (3 x n_segments) are the warm start;
  // followers0 fixes the first pair choice. With followers0, the first physical choice
  // found from it is kept (continuation); without, every choice is solved and the
  // physical one whose followers are least stretched is returned.
  StaticResult solve(const Eigen::Ref<const MatrixX>& delta_des, const VectorX* q0 = nullptr,
                     const MatrixX* T0 = nullptr, const std::vector<int>* followers0 = nullptr);

  // Only the given pairs: no switching.
  StaticResult solve_fixed(const Eigen::Ref<const MatrixX>& delta_des, const std::vector<int>& followers,
                           const VectorX* q0 = nullptr, const MatrixX* T0 = nullptr);

  // All tensions zero, no cable constraints: the 2n joint rows in q.
  StaticResult solve_unloaded(const VectorX* q0 = nullptr);

  // Step-by-step, each step warm-started from the last converged one. delta_seq: steps x
  // 3 n_segments, row layout [segment][cable].
  StaticTrajectory solve_trajectory(const Eigen::Ref<const MatrixX>& delta_seq, const VectorX* q0 = nullptr);

  const StaticOptions& options() const { return options_; }
  void set_options(const StaticOptions& options) {
    options.validate();
    options_ = options;
  }

 private:
  struct Attempt;
  Attempt newton(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& followers, const VectorX& q0,
                 const MatrixX* T0);
  void evaluate(const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& followers, const VectorX& x,
                bool with_jacobian);
  StaticResult finish(const Attempt& a, const Eigen::Ref<const MatrixX>* delta_des, const std::vector<int>& followers);
  bool physical(const Attempt& a) const;

  const TailModel& model_;
  StaticOptions options_;
  TailData data_;
  // workspace, sized once
  MatrixX T_, dfdq_, jac_, Jrow_;
  VectorX F_, forces_, row_;
  Eigen::PartialPivLU<MatrixX> lu_;
};

// The two tensioned cables (0-based, ascending) of a segment whose follower is f.
inline void tensioned_pair(int f, int& a, int& b) {
  a = f == 0 ? 1 : 0;
  b = f == 2 ? 1 : 2;
}

}  // namespace usrt
