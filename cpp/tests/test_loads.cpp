// Gravity, springs and the stop derive from their potentials; cables do virtual work
// -J^T T; the static stiffness is the derivative of the static rows.
#include <cmath>

#include "fixture.hpp"
#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/kinematics.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

// only the named load left on
Parameters only(const std::string& load) {
  Parameters p;
  if (load != "gravity") p.g = 0.0;
  if (load != "extension") {
    p.k_ex.assign(6, 0.0);
    p.f_spg0 = 0.0;
  }
  if (load != "compression") p.k_cp.assign(6, 0.0);
  if (load != "stop") p.k0 = 0.0;
  if (load == "extension") p.f_spg0 = 1.5;  // exercise the pretension term too
  return p;
}

VectorX conservative_rows(const TailModel& m, TailData& d, const VectorX& q) {
  forward_position(m, d, q);
  VectorX f = VectorX::Zero(m.nq);
  add_gravity_forces(m, d, f);
  add_spring_and_stop_forces(m, d, f);
  return f;
}

double potential(const TailModel& m, TailData& d, const VectorX& q) {
  forward_position(m, d, q);
  return potential_energy(m, d);
}

}  // namespace

class PotentialLoads : public ::testing::TestWithParam<std::string> {};

TEST_P(PotentialLoads, RowsAreMinusTheGradient) {
  const TailModel m{only(GetParam())};
  TailData d(m);
  std::mt19937 rng(3);
  // beyond beta_lim (35 deg) for the stop, ordinary bends otherwise
  const double spread = GetParam() == "stop" ? 1.0 : 0.5;
  int engaged = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const VectorX q = random_q(rng, m.nq, spread);
    const VectorX rows = conservative_rows(m, d, q);
    for (int i = 1; i <= m.n; ++i) engaged += d.sub[i].beta > m.params.beta_lim;
    const MatrixX grad = central_difference(
        [&](const VectorX& x) { return VectorX::Constant(1, potential(m, d, x)); }, q, 1e-7);
    EXPECT_TRUE(near(rows, -grad.transpose(), 1e-7)) << GetParam() << " trial " << trial;
    EXPECT_GT(rows.norm(), 1e-6);
  }
  if (GetParam() == "stop") {
    EXPECT_GT(engaged, 20);
  }
}

INSTANTIATE_TEST_SUITE_P(Each, PotentialLoads, ::testing::Values("gravity", "extension", "compression", "stop"));

TEST(Loads, CompressionSpringIsSmoothThroughStraight) {
  // moment -k_cp (beta / sin beta) n: linear, slope -k_cp, down to the straight pose and
  // across the series switch at sin^2(beta) = 1e-6 (kBendSeriesBelow), where the stiffness
  // on either side (a relative 1e-9 apart) is the same to rounding
  const TailModel m{only("compression")};
  TailData d(m);
  auto sin2 = [](double a) { return std::pow(std::sin(0.5 * a), 2) + std::pow(std::sin(a) * std::cos(0.5 * a), 2); };
  double lo = 1e-4, hi = 1e-2;
  for (int it = 0; it < 200; ++it) (sin2(0.5 * (lo + hi)) < kBendSeriesBelow ? lo : hi) = 0.5 * (lo + hi);
  const double below = lo * (1 - 1e-9), above = hi * (1 + 1e-9);
  ASSERT_LT(sin2(below), kBendSeriesBelow);
  ASSERT_GE(sin2(above), kBendSeriesBelow);
  Matrix2 K_below = Matrix2::Zero(), K_above = Matrix2::Zero();
  for (double a : {0.0, 1e-9, 1e-4, below, above, 1e-2}) {
    VectorX q = VectorX::Zero(m.nq);
    q[m.phi(2)] = a;
    q[m.theta(2)] = 0.5 * a;
    forward_position(m, d, q, true);
    const Matrix2& K = d.sub[2].compression.stiffness;
    EXPECT_NEAR(K(0, 0), -m.params.k_cp[1], 2e-4 * m.params.k_cp[1] + 1e-12) << a;
    EXPECT_TRUE(K.allFinite());
    if (a == below) K_below = K;
    if (a == above) K_above = K;
  }
  EXPECT_LT((K_below - K_above).cwiseAbs().maxCoeff(), 1e-12 * m.params.k_cp[1]);
}

TEST(Loads, CableRowsPerUnitTensionAreMinusJacobianTranspose) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.5);
    forward_position(m, d, q);
    MatrixX J(6, m.nq);
    cable_jacobian(m, d, J);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        MatrixX T = MatrixX::Zero(3, 2);
        T(j, k) = 1.0;
        VectorX f = VectorX::Zero(m.nq);
        add_cable_forces(m, d, T, f);
        // the same moment, from docs/model.md section 3: sum (h_i - o_i) x u_i / |u_i| on the joint axes
        VectorX direct = VectorX::Zero(m.nq);
        for (int i = 1; i <= m.seg_end[k]; ++i) {
          const Eigen::Vector3d u = hole_position(m, d, i - 1, j) - hole_position(m, d, i, j);
          const Eigen::Vector3d M = (hole_position(m, d, i, j) - d.o[i]).cross(u.normalized());
          direct[m.phi(i)] = d.rho[i].dot(M);
          direct[m.theta(i)] = d.gam[i].dot(M);
        }
        EXPECT_TRUE(near(f, -J.row(3 * k + j).transpose(), 1e-14));
        EXPECT_TRUE(near(f, direct, 1e-14));
      }
  }
}

TEST(Loads, StaticStiffnessMatchesFiniteDifferences) {
  Parameters p;
  p.f_spg0 = 0.7;
  const TailModel m{p};
  TailData d(m);
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.8);  // some joints past the stop
    MatrixX T = MatrixX::Random(3, 2).cwiseAbs() * 5.0;
    VectorX f(m.nq);
    MatrixX K(m.nq, m.nq);
    static_forces(m, d, q, T, f, &K);
    const MatrixX Kfd = central_difference(
        [&](const VectorX& x) {
          VectorX out(m.nq);
          static_forces(m, d, x, T, out, nullptr);
          return out;
        },
        q);
    EXPECT_TRUE(near(K, Kfd, 1e-7)) << "trial " << trial;
  }
}

TEST(Loads, GravityStiffnessProductIsTheDirectionalDerivativeOfItsRows) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(17);
  for (int trial = 0; trial < 6; ++trial) {
    // the level base, then tilted ones (g_b with all three components)
    if (trial > 0) d.base.gravity = m.params.g * random_q(rng, 3, 1.0).normalized();
    const VectorX q = random_q(rng, m.nq, 0.6), v = random_q(rng, m.nq, 1.0);
    auto rows = [&](const VectorX& x) {
      forward_kinematics(m, d, x);
      VectorX f = VectorX::Zero(m.nq);
      add_gravity_forces(m, d, f);
      return f;
    };
    const double h = 1e-6;
    const VectorX fd = (rows(q + h * v) - rows(q - h * v)) / (2 * h);
    forward_kinematics(m, d, q);
    VectorX product = VectorX::Constant(m.nq, 0.25);  // added to, not written over
    add_gravity_stiffness_product(m, d, v, product);
    EXPECT_TRUE(near(product - VectorX::Constant(m.nq, 0.25), fd, 1e-7)) << "trial " << trial;
    MatrixX K = MatrixX::Zero(m.nq, m.nq);
    add_gravity_stiffness(m, d, K);
    EXPECT_TRUE(near(product - VectorX::Constant(m.nq, 0.25), K * v, 1e-12)) << "trial " << trial;
  }
}
