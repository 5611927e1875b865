// Static model: residual, non-negative tensions and the pair switching of the
// reference sweep (docs/model.md section 7); failures are reported, never returned.
#include <cmath>

#include "fixture.hpp"
#include "usrt/cables.hpp"
#include "usrt/springs.hpp"
#include "usrt/statics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

// the reference sweep: phi = 0, theta_i = 15 deg cos(pi t / 0.5), 1 kHz
MatrixX reference_sweep(const TailModel& m, int steps = 501) {
  MatrixX seq(steps, 6);
  for (int s = 0; s < steps; ++s) {
    const double t = 0.5 * s / (steps - 1);
    VectorX q = VectorX::Zero(m.nq);
    for (int i = 1; i <= m.n; ++i) q[m.theta(i)] = 15.0 * M_PI / 180.0 * std::cos(M_PI * t / 0.5);
    const MatrixX delta = displacements(m, q);
    seq.row(s) = Eigen::Map<const VectorX>(delta.data(), 6).transpose();
  }
  return seq;
}

// independent residual: static rows at (q, T) and the tensioned cables' displacement error
double residual_of(const TailModel& m, const VectorX& q, const MatrixX& T, const MatrixX& delta_des,
                   const std::vector<int>& taut) {
  TailData d(m);
  VectorX f(m.nq);
  static_forces(m, d, q, T, f, nullptr);
  double r = f.lpNorm<Eigen::Infinity>();
  const MatrixX delta = displacements(m, q);
  for (int k = 0; k < m.n_segments; ++k)
    for (int j = 0; j < 3; ++j)
      if (taut[k] >> j & 1) r = std::max(r, std::abs(delta(j, k) - delta_des(j, k)));
  return r;
}

}  // namespace

TEST(Statics, ReferenceSweepSwitchesPairsSymmetrically) {
  const TailModel m{Parameters()};
  StaticSolver solver(m);
  const MatrixX seq = reference_sweep(m);
  const StaticTrajectory tr = solver.solve_trajectory(seq);
  ASSERT_EQ(tr.failed_steps, 0);
  const int steps = static_cast<int>(seq.rows());
  std::vector<int> sequence2;  // distinct taut sets of segment 2, in order
  for (int s = 0; s < steps; ++s) {
    MatrixX delta_des = Eigen::Map<const MatrixX>(seq.row(s).eval().data(), 3, 2);
    MatrixX T = Eigen::Map<const MatrixX>(tr.T.row(s).eval().data(), 3, 2);
    const std::vector<int> taut{tr.taut(s, 0), tr.taut(s, 1)};
    EXPECT_LT(residual_of(m, tr.q.row(s).transpose(), T, delta_des, taut), 1e-10) << "step " << s;
    EXPECT_GE(T.minCoeff(), -1e-9) << "step " << s;
    EXPECT_EQ(taut[0], 0b110) << "segment 1 keeps the upper pair 2+3, step " << s;
    if (sequence2.empty() || sequence2.back() != taut[1]) sequence2.push_back(taut[1]);
    // mirror image about mid-sweep (y -> -y): cable 1 keeps its tension, cables 2 and 3 swap
    const int mirror = steps - 1 - s;
    const MatrixX Tm = Eigen::Map<const MatrixX>(tr.T.row(mirror).eval().data(), 3, 2);
    const int swapped = (taut[1] & 1) | (taut[1] >> 1 & 1) << 2 | (taut[1] >> 2 & 1) << 1;
    if (tr.taut(mirror, 1) == swapped) {
      EXPECT_NEAR(T(0, 1), Tm(0, 1), 1e-6) << "step " << s;
      EXPECT_NEAR(T(1, 1), Tm(2, 1), 1e-6) << "step " << s;
      EXPECT_NEAR(T(1, 0), Tm(2, 0), 1e-6) << "step " << s;
    }
  }
  // segment 2: 1+2, then 2+3, then 1+3
  EXPECT_EQ(sequence2, (std::vector<int>{0b011, 0b110, 0b101}));
}

TEST(Statics, UnloadedTailRestsStraightOnZeroActuationSprings) {
  Parameters p;
  p.k_ex = zero_actuation_stiffness(p);
  const TailModel m{p};
  StaticSolver solver(m);
  const StaticResult r = solver.solve_unloaded();
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LT(r.q.lpNorm<Eigen::Infinity>(), 1e-9);
  TailData d(m);
  VectorX f(m.nq);
  static_forces(m, d, VectorX::Zero(m.nq), MatrixX::Zero(3, 2), f, nullptr);
  EXPECT_LT(f.lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(Statics, UnloadedDefaultTailSagsWithoutPushingThroughZero) {
  const TailModel m{Parameters()};
  StaticSolver solver(m);
  const StaticResult r = solver.solve_unloaded();
  ASSERT_TRUE(r.converged) << r.message;
  TailData d(m);
  VectorX f(m.nq);
  static_forces(m, d, r.q, MatrixX::Zero(3, 2), f, nullptr);
  EXPECT_LT(f.lpNorm<Eigen::Infinity>(), 1e-10);
  for (int i = 1; i <= m.n; ++i) EXPECT_NEAR(r.q[m.theta(i)], 0.0, 1e-12);  // no yaw load
}

TEST(Statics, FailuresAreReportedNotReturned) {
  const TailModel m{Parameters()};
  StaticOptions one;
  one.max_iterations = 1;
  StaticSolver hurried(m, one);
  VectorX q = VectorX::Constant(m.nq, 0.3);
  const StaticResult r = hurried.solve(displacements(m, q));
  EXPECT_FALSE(r.converged);
  EXPECT_GT(r.residual, one.tolerance);
  EXPECT_TRUE(r.q.array().isNaN().all());
  EXPECT_TRUE(r.T.array().isNaN().all());
  EXPECT_FALSE(r.message.empty());

  // every cable of segment 2 shortened by 30 cm, more than the segment is long: no shape does that
  StaticSolver solver(m);
  MatrixX impossible = MatrixX::Zero(3, 2);
  impossible.col(1).setConstant(-0.30);
  const StaticResult s = solver.solve(impossible);
  EXPECT_FALSE(s.converged);
  EXPECT_TRUE(s.q.array().isNaN().all());
  EXPECT_EQ(s.taut_choices, 49);  // every searched combination: 7 sets per segment
  EXPECT_NE(s.status, StaticStatus::converged);
  EXPECT_TRUE(std::isfinite(s.residual));
}

TEST(Statics, WarmStartNeedsFewIterations) {
  const TailModel m{Parameters()};
  StaticSolver solver(m);
  const MatrixX seq = reference_sweep(m);
  const StaticTrajectory tr = solver.solve_trajectory(seq);
  ASSERT_EQ(tr.failed_steps, 0);
  // steps 1 ms apart: Newton from the previous answer converges quadratically
  for (int s = 1; s < seq.rows(); ++s) EXPECT_LE(tr.iterations[s], 8) << "step " << s;
}

TEST(Statics, PitchingDownHangsSegmentTwoOnTheBottomCable) {
  // a pure pitch-down is pulled by cable 1 alone: a second taut cable would have to push
  const TailModel m{Parameters()};
  StaticSolver solver(m);
  VectorX q = VectorX::Zero(m.nq);
  for (int i = 1; i <= m.n; ++i) q[m.phi(i)] = -10.0 * M_PI / 180.0;
  const MatrixX delta_des = displacements(m, q);
  const StaticResult r = solver.solve(delta_des);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_EQ(r.taut[1], 0b001);
  EXPECT_GT(r.T(0, 1), 0.0);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j) {
      if (r.taut[k] >> j & 1) {
        EXPECT_GE(r.T(j, k), 0.0);
        EXPECT_NEAR(r.delta(j, k), delta_des(j, k), 1e-10);
      } else {
        EXPECT_EQ(r.T(j, k), 0.0);
        EXPECT_LE(r.delta(j, k), delta_des(j, k) + solver.options().slack_tolerance);
      }
    }
  // no pair holds here: each needs a pushing cable
  for (int pair : {0b011, 0b101, 0b110}) {
    const StaticResult p = solver.solve_fixed(delta_des, {r.taut[0], pair}, &r.q, &r.T);
    EXPECT_FALSE(p.converged && p.physical) << "pair mask " << pair;
  }
  // and the shape is symmetric in y: no yaw
  for (int i = 1; i <= m.n; ++i) EXPECT_NEAR(r.q[m.theta(i)], 0.0, 1e-9);
}
