// Mass matrix: symmetric positive definite, equal to the Newton-Euler inertia rows'
// qdd-columns and to sum m Jc^T Jc + Jw^T I Jw; bias equal to Lagrange's terms.
#include "fixture.hpp"
#include "usrt/inertia.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {
MatrixX mass(const TailModel& m, TailData& d, const VectorX& q) {
  forward_kinematics(m, d, q);
  MatrixX M(m.nq, m.nq);
  mass_matrix(m, d, M);
  return M;
}
}  // namespace

TEST(Inertia, MassMatrixIsSymmetricPositiveDefinite) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const MatrixX M = mass(m, d, random_q(rng, m.nq, 1.0));
    EXPECT_LT(max_abs(M - M.transpose()), 1e-18);
    EXPECT_EQ(Eigen::LLT<MatrixX>(M).info(), Eigen::Success);
  }
}

TEST(Inertia, MassMatrixEqualsNewtonEulerColumns) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(19);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 1.0), qd = random_q(rng, m.nq, 3.0);
    const MatrixX M = mass(m, d, q);
    VectorX h(m.nq);
    forward_velocity(m, d, qd);
    bias_forces(m, d, h);
    for (int b = 0; b < m.nq; ++b) {
      VectorX rows = VectorX::Zero(m.nq);
      forward_acceleration(m, d, VectorX::Unit(m.nq, b));
      add_inertia_forces(m, d, rows);
      EXPECT_TRUE(near(-(rows + h), M.col(b), 1e-12));
    }
  }
}

TEST(Inertia, KineticEnergyIsHalfQdMQd) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(23);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 1.0), qd = random_q(rng, m.nq, 3.0);
    const MatrixX M = mass(m, d, q);
    forward_velocity(m, d, qd);
    EXPECT_NEAR(kinetic_energy(m, d), 0.5 * qd.dot(M * qd), 1e-14);
  }
}

TEST(Inertia, BiasMatchesLagrange) {
  // h = Mdot qd - dK/dq with K = qd^T M(q) qd / 2
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(29);
  const double eps = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 1.0), qd = random_q(rng, m.nq, 3.0);
    const MatrixX Mdot = (mass(m, d, q + eps * qd) - mass(m, d, q - eps * qd)) / (2 * eps);
    const MatrixX dK = central_difference(
        [&](const VectorX& x) { return VectorX::Constant(1, 0.5 * qd.dot(mass(m, d, x) * qd)); }, q);
    const VectorX lagrange = Mdot * qd - dK.transpose();
    forward_kinematics(m, d, q);
    forward_velocity(m, d, qd);
    VectorX h(m.nq);
    bias_forces(m, d, h);
    EXPECT_TRUE(near(h, lagrange, 1e-7));
  }
}

TEST(Inertia, TheTailsWrenchIsMinusTheRateOfItsMomentum) {
  // docs/model.md section 8: sum F_j = -dP/dt and sum N_j + c_j x F_j = -dH_o/dt about o_1, with
  // P and H_o summed over the links from their COM velocities and angular velocities
  const TailModel m{Parameters()};
  TailData d(m);
  auto momentum = [&](const VectorX& q, const VectorX& qd) {
    forward_kinematics(m, d, q);
    forward_velocity(m, d, qd);
    Eigen::Vector3d P = Eigen::Vector3d::Zero(), H = Eigen::Vector3d::Zero(), v_o = Eigen::Vector3d::Zero();
    for (int i = 1; i <= m.n; ++i) {
      if (i > 1) v_o += d.omega[i - 1].cross(d.o[i] - d.o[i - 1]);
      const Eigen::Vector3d v_c = v_o + d.omega[i].cross(d.c[i] - d.o[i]);
      const Eigen::Matrix3d I = d.R[i] * m.inertia_body[i] * d.R[i].transpose();
      P += m.params.mass[i - 1] * v_c;
      H += d.c[i].cross(m.params.mass[i - 1] * v_c) + I * d.omega[i];
    }
    Eigen::Matrix<double, 6, 1> out;
    out << P, H;
    return out;
  };
  std::mt19937 rng(53);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 1.0), qd = random_q(rng, m.nq, 3.0), qdd = random_q(rng, m.nq, 30.0);
    const double h = 1e-6;
    const Eigen::Matrix<double, 6, 1> rate =
        (momentum(q + h * qd + 0.5 * h * h * qdd, qd + h * qdd) - momentum(q - h * qd + 0.5 * h * h * qdd, qd - h * qdd)) /
        (2 * h);
    forward_kinematics(m, d, q);
    forward_velocity(m, d, qd);
    forward_acceleration(m, d, qdd);
    EXPECT_TRUE(near(d.inertia_force, -rate.head<3>(), 1e-7)) << "trial " << trial;
    EXPECT_TRUE(near(d.inertia_moment, -rate.tail<3>(), 1e-7)) << "trial " << trial;
  }
}
