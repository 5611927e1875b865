// Kinematics against closed forms and the cable Jacobian against finite differences.
#include <cmath>

#include "fixture.hpp"
#include "usrt/cables.hpp"
#include "usrt/kinematics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {
VectorX flat(const MatrixX& delta) { return Eigen::Map<const VectorX>(delta.data(), delta.size()); }
}  // namespace

TEST(Kinematics, StraightTail) {
  const TailModel m{Parameters()};
  TailData d(m);
  const VectorX q = VectorX::Zero(m.nq);
  forward_kinematics(m, d, q);
  for (int i = 1; i <= m.n; ++i) {
    EXPECT_TRUE(near(d.o[i], Eigen::Vector3d(0, 0, 0.080 * (i - 1)), 1e-15));
    EXPECT_TRUE(near(d.d[i], Eigen::Vector3d(0, 0, 0.080 * (i - 1) + 0.075), 1e-15));
    EXPECT_TRUE(near(d.c[i], Eigen::Vector3d(0, 0, 0.080 * (i - 1) + 0.072), 1e-15));
    EXPECT_TRUE(near(d.rho[i], Eigen::Vector3d::UnitY(), 0));
    EXPECT_TRUE(near(d.gam[i], Eigen::Vector3d::UnitX(), 0));
  }
  // every hole-to-hole chord is L_H2H0 at q = 0, so every delta vanishes
  for (int i = 1; i <= m.n; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR((hole_position(m, d, i - 1, j) - hole_position(m, d, i, j)).norm(), 0.080, 1e-15);
  EXPECT_LT(max_abs(displacements(m, d, q)), 1e-15);
  // cable 1 at the bottom (-x), cable 2 on -y, cable 3 on +y
  EXPECT_NEAR(hole_position(m, d, 0, 0).x(), -0.0325, 1e-15);
  EXPECT_LT(hole_position(m, d, 0, 1).y(), 0);
  EXPECT_GT(hole_position(m, d, 0, 2).y(), 0);
}

TEST(Kinematics, SingleJointPitchAndYaw) {
  const TailModel m{Parameters()};
  TailData d(m);
  const double a = 0.3, r = 0.0325, L = 0.075, e0 = 0.005;
  // pitch of joint 1 bends the tail up (+x)
  VectorX q = VectorX::Zero(m.nq);
  q[m.phi(1)] = a;
  forward_kinematics(m, d, q);
  EXPECT_TRUE(near(d.d[1], Eigen::Vector3d(L * std::sin(a), 0, L * std::cos(a)), 1e-15));
  EXPECT_TRUE(near(d.d[6], Eigen::Vector3d(0.475 * std::sin(a), 0, 0.475 * std::cos(a)), 1e-14));
  // planar chord of cable 1 (bottom): from (-r, -e0) to the rotated (-r, L)
  const double x1 = -r * std::cos(a) + L * std::sin(a), z1 = r * std::sin(a) + L * std::cos(a);
  const double ell1 = std::hypot(x1 + r, z1 + e0);
  const MatrixX delta = displacements(m, d, q);
  EXPECT_NEAR(delta(0, 0), ell1 - 0.080, 1e-15);
  EXPECT_NEAR(delta(0, 1), ell1 - 0.080, 1e-15);  // both segments share subsegment 1
  EXPECT_GT(delta(0, 0), 0);                       // bending up lengthens the bottom cable
  EXPECT_LT(delta(1, 0), 0);
  EXPECT_NEAR(delta(1, 0), delta(2, 0), 1e-15);    // the upper pair is symmetric in y

  // yaw of joint 2 bends towards -y, shortening cable 2
  q.setZero();
  q[m.theta(2)] = a;
  forward_kinematics(m, d, q);
  EXPECT_TRUE(near(d.d[2], Eigen::Vector3d(0, -L * std::sin(a), 0.080 + L * std::cos(a)), 1e-15));
  const MatrixX dy = displacements(m, d, q);
  EXPECT_LT(dy(1, 0), 0);
  EXPECT_GT(dy(2, 0), 0);
  EXPECT_NEAR(dy(0, 1), dy(0, 0), 1e-15);
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.5);
    forward_position(m, d, q);
    MatrixX J(6, m.nq);
    cable_jacobian(m, d, J);
    const MatrixX Jfd = central_difference([&](const VectorX& x) { return flat(displacements(m, d, x)); }, q);
    EXPECT_TRUE(near(J, Jfd, 1e-8));
    // segment 1 cables do not see joints 4..6
    for (int i = 4; i <= 6; ++i) EXPECT_EQ(J(0, m.phi(i)), 0.0);
  }
}

TEST(Kinematics, JdotQdotMatchesFiniteDifferences) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.5), qd = random_q(rng, m.nq, 2.0);
    forward_position(m, d, q, true);
    forward_velocity(m, d, qd);
    VectorX jdqd(6);
    cable_jdot_qdot(m, d, jdqd);
    // d/dt (J(q) qd) along q(t) = q + t qd
    auto Jqd = [&](double t) {
      const VectorX x = q + t * qd;
      forward_position(m, d, x);
      MatrixX J(6, m.nq);
      cable_jacobian(m, d, J);
      return VectorX(J * qd);
    };
    const double h = 1e-6;
    EXPECT_TRUE(near(jdqd, (Jqd(h) - Jqd(-h)) / (2 * h), 1e-7));
  }
}
