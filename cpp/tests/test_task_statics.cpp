// Inverse statics (docs/model.md section 9): the task kinematics and the static rows' curvature
// against central differences of what they differentiate, and the solver's answers against
// the static model they must satisfy.
#include <cmath>

#include "fixture.hpp"
#include "usrt/compression_spring.hpp"
#include "usrt/extension_spring.hpp"
#include "usrt/gravity.hpp"
#include "usrt/static_curvature.hpp"
#include "usrt/springs.hpp"
#include "usrt/statics.hpp"
#include "usrt/task_kinematics.hpp"
#include "usrt/task_statics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

// the static rows within the stops, and their derivative in q (at fixed T)
VectorX rows_within_stops(const TailModel& m, const VectorX& q, const MatrixX& T, MatrixX* K = nullptr) {
  TailData d(m);
  forward_position(m, d, q, K != nullptr);
  VectorX F = VectorX::Zero(m.nq);
  add_gravity_forces(m, d, F);
  add_extension_spring_forces(m, d, F);
  add_compression_spring_forces(m, d, F);
  add_cable_forces(m, d, T, F);
  if (K != nullptr) {
    K->setZero(m.nq, m.nq);
    add_gravity_stiffness(m, d, *K);
    add_extension_spring_stiffness(m, d, *K);
    add_compression_spring_stiffness(m, d, *K);
    add_cable_stiffness(m, d, T, *K);
  }
  return F;
}

Eigen::Vector3d tip_of(const TailModel& m, const VectorX& q) {
  TailData d(m);
  forward_kinematics(m, d, q);
  return tip_position(m, d);
}

}  // namespace

TEST(TaskKinematics, JacobiansAndHessiansMatchCentralDifferences) {
  const TailModel m{Parameters()};
  std::mt19937 rng(3);
  TailData d(m);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.5);
    forward_kinematics(m, d, q);
    MatrixX D(3, m.nq);
    tip_jacobian(m, d, D);
    EXPECT_TRUE(near(D, central_difference([&](const VectorX& x) { return VectorX(tip_of(m, x)); }, q), 1e-8));
    const Eigen::Vector3d w(0.3, -1.2, 0.7);
    MatrixX H = MatrixX::Zero(m.nq, m.nq);
    add_tip_hessian(m, d, w, H);
    const MatrixX Hfd = central_difference(
        [&](const VectorX& x) {
          TailData dx(m);
          forward_kinematics(m, dx, x);
          MatrixX Dx(3, m.nq);
          tip_jacobian(m, dx, Dx);
          return VectorX(Dx.transpose() * w);
        },
        q);
    EXPECT_TRUE(near(H, Hfd, 1e-7));
    for (int body : {3, 6}) {
      MatrixX Z(3, m.nq);
      direction_jacobian(m, d, body, Z);
      const MatrixX Zfd = central_difference(
          [&](const VectorX& x) {
            TailData dx(m);
            forward_kinematics(m, dx, x);
            return VectorX(body_direction(dx, body));
          },
          q);
      EXPECT_TRUE(near(Z, Zfd, 1e-8)) << "body " << body;
      MatrixX Hz = MatrixX::Zero(m.nq, m.nq);
      add_direction_hessian(m, d, body, w, Hz);
      const MatrixX Hzfd = central_difference(
          [&](const VectorX& x) {
            TailData dx(m);
            forward_kinematics(m, dx, x);
            MatrixX Zx(3, m.nq);
            direction_jacobian(m, dx, body, Zx);
            return VectorX(Zx.transpose() * w);
          },
          q);
      EXPECT_TRUE(near(Hz, Hzfd, 1e-7)) << "body " << body;
    }
  }
}

TEST(StaticCurvature, MatchesCentralDifferencesOfTheStiffness) {
  const TailModel m{Parameters()};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 20.0);
  for (int trial = 0; trial < 6; ++trial) {
    // near the straight tail too, where the compression spring's series takes over
    const VectorX q = random_q(rng, m.nq, trial == 0 ? 1e-5 : 0.45);
    MatrixX T(3, 2);
    for (int c = 0; c < 6; ++c) T(c % 3, c / 3) = u(rng);
    const VectorX lambda = random_q(rng, m.nq, 2.0);
    TailData d(m);
    forward_position(m, d, q, true);
    MatrixX H = MatrixX::Zero(m.nq, m.nq);
    add_static_curvature(m, d, lambda, T, H);
    const MatrixX Hfd = central_difference(
        [&](const VectorX& x) {
          MatrixX K;
          rows_within_stops(m, x, T, &K);
          return VectorX(K.transpose() * lambda);
        },
        q, 1e-6);
    EXPECT_TRUE(near(H, Hfd, 1e-6)) << "trial " << trial;
    EXPECT_LT(max_abs(H - H.transpose()), 1e-9 * std::max(1.0, max_abs(H)));
  }
}

TEST(StaticCurvature, BendDerivativesMatchCentralDifferences) {
  const TailModel m{Parameters()};
  std::mt19937 rng(7);
  TailData d(m);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.6);
    joint_trig(m, d, q);
    for (int i = 1; i <= m.n; ++i) {
      const BendDerivatives b = bend_derivatives(d, i);
      const auto beta = [&](const VectorX& x) {
        VectorX out(1);
        out[0] = std::acos(std::cos(x[m.phi(i)]) * std::cos(x[m.theta(i)]));
        return out;
      };
      EXPECT_NEAR(b.beta, beta(q)[0], 1e-14);
      const MatrixX g = central_difference(beta, q);
      EXPECT_NEAR(b.gradient[0], g(0, m.phi(i)), 1e-8);
      EXPECT_NEAR(b.gradient[1], g(0, m.theta(i)), 1e-8);
      const MatrixX h = central_difference(
          [&](const VectorX& x) {
            TailData dx(m);
            joint_trig(m, dx, x);
            return VectorX(bend_derivatives(dx, i).gradient);
          },
          q);
      EXPECT_NEAR(b.hessian(0, 0), h(0, m.phi(i)), 1e-7);
      EXPECT_NEAR(b.hessian(0, 1), h(0, m.theta(i)), 1e-7);
      EXPECT_NEAR(b.hessian(1, 1), h(1, m.theta(i)), 1e-7);
    }
  }
}

TEST(TaskStatics, DirectionsOfAStaticShapeGiveThatShapeBack) {
  const TailModel m{Parameters()};
  StaticSolver statics(m);
  TaskSolver solver(m);
  std::mt19937 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const VectorX q_cmd = random_q(rng, m.nq, 0.35);
    const MatrixX delta = displacements(m, q_cmd);
    const StaticResult s = statics.solve(delta);
    if (!s.converged || !all_pairs(s.taut)) continue;
    TailData d(m);
    joint_trig(m, d, s.q);
    bool within = true;
    for (int i = 1; i <= m.n; ++i) within &= bend_derivatives(d, i).beta < m.params.beta_lim;
    if (!within) continue;
    forward_kinematics(m, d, s.q);
    MatrixX z(3, 2);
    z.col(0) = body_direction(d, 3);
    z.col(1) = body_direction(d, 6);
    const TaskResult r = solver.solve(TaskKind::directions, z);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_TRUE(r.reachable);
    EXPECT_LT(max_abs(r.q - s.q), 1e-9) << "trial " << trial;
    EXPECT_LT(max_abs(rows_within_stops(m, r.q, r.T)), 1e-9);
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST(TaskStatics, ATipBeyondTheStraightTailIsTheStraightTailAway) {
  Parameters p;
  p.k_ex = zero_actuation_stiffness(p);  // the unloaded tail rests straight: the farthest reachable tip
  const TailModel m{p};
  TaskSolver solver(m);
  const double reach = 5 * m.params.l_j2j + m.params.l_j2d;  // the straight tail's tip, on e_z
  const MatrixX target = Eigen::Vector3d(0.0, 0.0, reach + 0.1);
  const TaskResult r = solver.solve(TaskKind::tip, target);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_FALSE(r.reachable);
  EXPECT_NEAR(r.residual, 0.1, 1e-9);
  EXPECT_LT(max_abs(r.q), 1e-6);
  EXPECT_LT(max_abs(rows_within_stops(m, r.q, r.T)), 1e-9);
}

TEST(TaskStatics, EachStepOfATipPathIsTheWarmSolveOfItsTarget) {
  // examples/tip_circle.csv's circle: a path long enough for the chord's factorisation to age
  // and be factored again along it
  const TailModel m{Parameters()};
  TaskSolver solver(m), warm(m);
  const int steps = 501;
  MatrixX circle(steps, 3);
  for (int s = 0; s < steps; ++s) {
    const double a = 2 * M_PI * s / (steps - 1.0);
    circle.row(s) << 0.1 * std::cos(a), 0.1 * std::sin(a), 0.42;
  }
  const TaskTrajectory tr = solver.solve_trajectory(TaskKind::tip, circle);
  ASSERT_EQ(tr.failed_steps, 0);
  EXPECT_EQ(tr.unreachable_steps, 0);
  for (int s = 0; s < steps; ++s) {
    const VectorX q = tr.q.row(s).transpose();
    MatrixX T(3, 2);
    for (int c = 0; c < 6; ++c) T(c % 3, c / 3) = tr.T(s, c);
    EXPECT_LT((tip_of(m, q) - circle.row(s).transpose()).norm(), 1e-9) << "step " << s;
    EXPECT_LT(max_abs(rows_within_stops(m, q, T)), 1e-9) << "step " << s;
    if (s % 10 != 1) continue;
    // the least-tension member of the target's family: the answer a solve from the step before finds
    const VectorX q_before = tr.q.row(s - 1).transpose();
    const TaskResult r = warm.solve(TaskKind::tip, circle.row(s).transpose(), &q_before);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_LT(max_abs(r.q - q), 1e-7) << "step " << s;
  }
}
