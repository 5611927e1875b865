// The tail on a moving base and on a floating body (docs/model.md section 8): the inertia
// derivatives with the base's motion against forward AutoDiff, the DAE Jacobian with a
// moving base and with a body against finite differences of the residual, consistent
// states, and the impact's momentum.

#include <string>

#include "dae_checks.hpp"
#include "fixture.hpp"
#include "inertia_ad.hpp"
#include "usrt/body_wrench.hpp"
#include "usrt/dynamics.hpp"
#include "usrt/floating_body.hpp"
#include "usrt/forward.hpp"
#include "usrt/inertia_derivatives.hpp"
#include "usrt/kinematics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

BaseState random_base(std::mt19937& rng) {
  BaseState b;
  b.gravity = random_q(rng, 3, 10.0);
  b.angular_velocity = random_q(rng, 3, 4.0);
  b.angular_acceleration = random_q(rng, 3, 40.0);
  b.acceleration = random_q(rng, 3, 20.0);
  return b;
}

// a small legged robot's body: 4 kg, its COM ahead of the tail's base, a full inertia tensor
Body robot_body() {
  Body b;
  b.mass = 4.0;
  b.com = Eigen::Vector3d(0.01, -0.005, -0.25);
  b.inertia << 0.067, 0.002, -0.001, 0.002, 0.058, 0.003, -0.001, 0.003, 0.018;
  return b;
}

// y and y' of the tail with a body, at random, the quaternion near unit length
void random_body_state(std::mt19937& rng, const DaeModel& dae, VectorX& y, VectorX& yp) {
  const int n = dae.size(), nq = dae.model().nq, o = dae.body()->offset();
  y.resize(n);
  yp.resize(n);
  y.head(o) << random_q(rng, nq, 0.8), random_q(rng, nq, 3.0), random_q(rng, o - 2 * nq, 5.0);
  yp.head(o) << random_q(rng, nq, 3.0), random_q(rng, nq, 30.0), random_q(rng, o - 2 * nq, 1.0);
  VectorX q = random_q(rng, 4, 1.0);
  q *= 1.01 / q.norm();  // off unit length: the normalisation's terms in play
  y.segment(o, FloatingBody::kStates) << q, random_q(rng, 12, 3.0);
  yp.segment(o, FloatingBody::kStates) = random_q(rng, FloatingBody::kStates, 10.0);
}

}  // namespace

TEST(FloatingBody, InertiaDerivativesWithTheBaseEqualAutoDiff) {
  using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  const TailModel m{Parameters()};
  TailData d(m);
  const int nq = m.nq, nv = 2 * nq + 9;
  std::mt19937 rng(71);
  for (int trial = 0; trial < 4; ++trial) {
    const VectorX q = random_q(rng, nq, 1.0), qd = random_q(rng, nq, 3.0), qdd = random_q(rng, nq, 30.0);
    d.base = random_base(rng);
    forward_kinematics(m, d, q);
    MatrixX dq(nq, nq), dqd(nq, nq);
    BaseDerivatives bd;
    inertia_row_derivatives(m, d, qd, qdd, dq, dqd, &bd);

    std::vector<AD> qa(nq), qda(nq), base(9), out(nq), wrench(6);
    for (int a = 0; a < nq; ++a) {
      qa[a] = AD(q[a], nv, a);
      qda[a] = AD(qd[a], nv, nq + a);
    }
    const Eigen::Vector3d parts[3] = {d.base.angular_velocity, d.base.angular_acceleration, d.base.acceleration};
    for (int x = 0; x < 9; ++x) base[x] = AD(parts[x / 3][x % 3], nv, 2 * nq + x);
    inertia_rows_generic(m, qa, qda, qdd, out, &base, &wrench);
    MatrixX rows(nq, nv), total(6, nv);
    for (int r = 0; r < nq; ++r) rows.row(r) = out[r].derivatives().transpose();
    for (int r = 0; r < 6; ++r) total.row(r) = -wrench[r].derivatives().transpose();  // sum F = -wrench
    // the q and qd derivatives on a moving base
    EXPECT_TRUE(near(dq, rows.leftCols(nq), 1e-11)) << trial;
    EXPECT_TRUE(near(dqd, rows.middleCols(nq, nq), 1e-11)) << trial;
    // the base's columns
    EXPECT_TRUE(near(bd.rows_domega, rows.middleCols(2 * nq, 3), 1e-11)) << trial;
    EXPECT_TRUE(near(-bd.coupling.transpose(), rows.rightCols(6), 1e-11)) << trial;
    EXPECT_TRUE(near(bd.force_dq, total.leftCols(nq), 1e-11)) << trial;
    EXPECT_TRUE(near(bd.force_dqd, total.middleCols(nq, nq), 1e-11)) << trial;
    EXPECT_TRUE(near(bd.force_domega, total.middleCols(2 * nq, 3), 1e-11)) << trial;
    EXPECT_TRUE(near(bd.inertia, total.rightCols(6), 1e-11)) << trial;
    // the fast pass on the same base agrees with the oracle's values
    forward_velocity(m, d, qd);
    forward_acceleration(m, d, qdd);
    for (int r = 0; r < nq; ++r) EXPECT_NEAR(out[r].value(), d.inertia[r], 1e-12);
    for (int x = 0; x < 3; ++x) {
      EXPECT_NEAR(wrench[x].value(), d.inertia_moment[x], 1e-12);
      EXPECT_NEAR(wrench[3 + x].value(), d.inertia_force[x], 1e-12);
    }
  }
}

TEST(FloatingBody, JacobianOnAMovingBaseMatchesFiniteDifferences) {
  const TailModel m{Parameters()};
  DaeModel dae(m);
  std::mt19937 rng(73);
  const int n = dae.size(), nq = m.nq;
  CableTargets targets;
  targets.delta = MatrixX::Random(3, 2) * 0.01;
  targets.rate = MatrixX::Random(3, 2) * 0.1;
  targets.accel = MatrixX::Random(3, 2);
  const std::vector<int> taut{0b110, 0b011};
  for (int trial = 0; trial < 3; ++trial) {
    dae.set_base(random_base(rng));
    VectorX y(n), yp(n);
    y << random_q(rng, nq, 0.8), random_q(rng, nq, 3.0), random_q(rng, 6, 5.0);
    yp << random_q(rng, nq, 3.0), random_q(rng, nq, 30.0), random_q(rng, 6, 1.0);
    expect_jacobian_matches_differences(dae, targets, taut, y, yp, 321.0, "trial " + std::to_string(trial));
  }
}

TEST(FloatingBody, JacobianWithABodyMatchesFiniteDifferences) {
  const TailModel m{Parameters()};
  DaeModel dae(m);
  const Body body = robot_body();
  dae.set_body(&body);
  std::mt19937 rng(79);
  const int n = dae.size();
  ASSERT_EQ(n, 2 * m.nq + 6 + FloatingBody::kStates);
  CableTargets targets;
  targets.delta = MatrixX::Random(3, 2) * 0.01;
  targets.rate = MatrixX::Random(3, 2) * 0.1;
  targets.accel = MatrixX::Random(3, 2);
  for (const std::vector<int>& taut : {std::vector<int>{0b110, 0b011}, std::vector<int>{0, 0}}) {
    for (int trial = 0; trial < 3; ++trial) {
      VectorX y, yp;
      random_body_state(rng, dae, y, yp);
      const std::string what = "taut " + std::to_string(taut[0]) + "," + std::to_string(taut[1]) + ", trial " +
                               std::to_string(trial);
      expect_jacobian_matches_differences(dae, targets, taut, y, yp, 250.0, what);
      expect_reformed_jacobian_is_direct(dae, taut, y, yp, 3.1e3, what);
    }
  }
}

TEST(FloatingBody, ConsistentStatesSolveTheResidual) {
  // with and without cable friction (its chord tensions in the joint rows at the rates J v)
  for (const double mu : {0.0, 0.15}) {
    Parameters params;
    params.mu_cable = mu;
    const TailModel m{params};
    DaeModel dae(m);
    const Body body = robot_body();
    CableTargets targets;
    targets.delta = MatrixX::Random(3, 2) * 0.01;
    targets.rate = MatrixX::Random(3, 2) * 0.1;
    targets.accel = MatrixX::Random(3, 2);
    std::mt19937 rng(83);
    for (const bool floating : {false, true}) {
      dae.set_body(floating ? &body : nullptr);
      if (!floating) dae.set_base(random_base(rng));
      for (const std::vector<int>& taut : {std::vector<int>{0b110, 0b011}, std::vector<int>{0b001, 0}}) {
        const int n = dae.size(), nq = m.nq;
        VectorX y, yp;
        if (floating) {
          random_body_state(rng, dae, y, yp);
          y.segment<4>(dae.body()->offset()).normalize();
        } else {
          y = VectorX::Zero(n);
          y.head(2 * nq) << random_q(rng, nq, 0.5), random_q(rng, nq, 2.0);
        }
        ASSERT_TRUE(dae.consistent_state(&targets, taut, y, yp));
        VectorX F(n);
        dae.residual(&targets, taut, y, yp, F);
        Eigen::Index worst;
        F.cwiseAbs().maxCoeff(&worst);
        EXPECT_LT(F.lpNorm<Eigen::Infinity>(), 1e-9) << (floating ? "body" : "moving base") << ", mu " << mu
                                                     << ", row " << worst;
      }
    }
  }
}

TEST(FloatingBody, AnImpactKeepsTheSystemsMomentum) {
  // the cables' impulse is internal: the spatial momentum of tail and body about o_1 is the
  // same before and after (I_0 V_0 + sum_i I_i V_i, from the links' velocities); so is the
  // cables' friction between them and the disks
  for (const double mu : {0.0, 0.15}) {
    Parameters params;
    params.mu_cable = mu;
    const TailModel m{params};
    DaeModel dae(m);
    const Body body = robot_body();
    dae.set_body(&body);
    CableTargets targets;
    targets.delta = MatrixX::Zero(3, 2);
    targets.rate = MatrixX::Constant(3, 2, -0.2);  // the cables pulled in fast
    targets.accel = MatrixX::Zero(3, 2);
    std::mt19937 rng(89);
    VectorX y, yp;
    random_body_state(rng, dae, y, yp);
    y.segment<4>(dae.body()->offset()).normalize();
    const int nq = m.nq, o = dae.body()->offset();
    auto momentum = [&](const VectorX& s) {
      TailData d(m);
      forward_kinematics(m, d, s.head(nq));
      d.base.angular_velocity = s.segment<3>(o + FloatingBody::kOmega);
      forward_velocity(m, d, s.segment(nq, nq));
      // the base's linear velocity in base axes, then each link's COM velocity
      const Eigen::Vector3d u = dae.body()->get(s).orientation.conjugate() * Eigen::Vector3d(s.segment<3>(o + FloatingBody::kVelocity));
      const Eigen::Vector3d w0 = d.base.angular_velocity;
      Eigen::Matrix<double, 6, 1> h;
      h << body.inertia * w0 + body.com.cross(body.mass * (u + w0.cross(body.com))), body.mass * (u + w0.cross(body.com));
      Eigen::Vector3d v_o = u;
      for (int i = 1; i <= m.n; ++i) {
        if (i > 1) v_o += d.omega[i - 1].cross(d.o[i] - d.o[i - 1]);
        const Eigen::Vector3d v_c = v_o + d.omega[i].cross(d.c[i] - d.o[i]);
        const Eigen::Matrix3d I = d.R[i] * m.inertia_body[i] * d.R[i].transpose();
        h.head<3>() += I * d.omega[i] + d.c[i].cross(m.params.mass[i - 1] * v_c);
        h.tail<3>() += m.params.mass[i - 1] * v_c;
      }
      return h;
    };
    const Eigen::Matrix<double, 6, 1> before = momentum(y);
    MatrixX impulse;
    ASSERT_TRUE(dae.impact(targets, {0b011, 0b110}, y, impulse));
    EXPECT_GT(impulse.maxCoeff(), 1e-3);  // it did pull
    EXPECT_TRUE(near(momentum(y), before, 1e-12)) << "mu " << mu;
  }
}

TEST(FloatingBody, RefusesABodyThatIsNotRigid) {
  Body b = robot_body();
  EXPECT_NO_THROW(b.validate());
  b.mass = 0.0;
  EXPECT_THROW(b.validate(), std::invalid_argument);
  b = robot_body();
  b.inertia(0, 1) = 0.01;  // not symmetric
  EXPECT_THROW(b.validate(), std::invalid_argument);
  b = robot_body();
  b.inertia = Eigen::Vector3d(0.01, 0.01, 0.05).asDiagonal();  // 0.01 + 0.01 < 0.05
  EXPECT_THROW(b.validate(), std::invalid_argument);
}

TEST(BodyWrench, StaticsIsTheWeightAndItsMoment) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(97);
  d.base.gravity = random_q(rng, 3, 10.0);
  forward_kinematics(m, d, random_q(rng, m.nq, 0.6));
  const Wrench w = static_body_wrench(m, d);
  Eigen::Vector3d F = Eigen::Vector3d::Zero(), M = Eigen::Vector3d::Zero();
  for (int i = 1; i <= m.n; ++i) {
    F += m.params.mass[i - 1] * d.base.gravity;
    M += d.c[i].cross(m.params.mass[i - 1] * d.base.gravity);
  }
  EXPECT_TRUE(near(w.head<3>(), F, 1e-15));
  EXPECT_TRUE(near(w.tail<3>(), M, 1e-15));
  EXPECT_THROW(body_wrench(m, d), std::logic_error);  // the dynamic one needs the Newton-Euler pass
}
