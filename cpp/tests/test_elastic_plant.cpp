// The elastic-cable plant: its DAE Jacobian against central differences of its residual,
// the tension law, and rest under gravity and springs.
#include <gtest/gtest.h>

#include <random>

#include "fixture.hpp"
#include "usrt/elastic_plant.hpp"
#include "usrt/forward.hpp"
#include "usrt/statics.hpp"

namespace usrt {
namespace {

using test::central_difference;
using test::near;

struct PlantTest : ::testing::Test {
  TailModel model{Parameters{}};
  std::mt19937 rng{7};
};

TEST_F(PlantTest, JacobianMatchesCentralDifferences) {
  PlantOptions o;
  ElasticCablePlant plant(model, o);
  const int nq = model.nq, n = plant.dae_size();
  const VectorX q = test::random_q(rng, nq, 0.3), v = test::random_q(rng, nq, 2.0);
  // motors paid out 1 mm less than the shape asks on cables 1 and 2 (taut), 1 mm more on 3
  // (slack), and one cable in the toe
  MatrixX u = test::displacements(model, q);
  u.row(0).array() -= 1e-3;
  u.row(1).array() -= 1e-3;
  u.row(2).array() += 1e-3;
  u(0, 1) = test::displacements(model, q)(0, 1) - 0.5 * o.toe_band();  // in the toe
  plant.reset(0.0, q, v, u);
  VectorX y(n), yp(n);
  y << q, v, VectorX::Constant(n - 2 * nq, 3.0);
  yp = VectorX::Zero(n);
  yp.head(nq) = v + test::random_q(rng, nq, 0.1);
  yp.segment(nq, nq) = test::random_q(rng, nq, 5.0);
  const double cj = 250.0;
  MatrixX jac(n, n);
  plant.jacobian(0.0, y, yp, cj, jac);
  auto F = [&](const VectorX& yy) {
    VectorX out(n);
    plant.residual(0.0, yy, yp, out);
    return out;
  };
  auto Fp = [&](const VectorX& ypp) {
    VectorX out(n);
    plant.residual(0.0, y, ypp, out);
    return out;
  };
  const MatrixX fd = central_difference(F, y, 1e-7) + cj * central_difference(Fp, yp, 1e-7);
  EXPECT_TRUE(near(jac, fd, 1e-5));
}

TEST_F(PlantTest, TensionIsElasticAndOnlyPulls) {
  PlantOptions o;
  o.stiffness = 1e4, o.damping = 0.0, o.toe_tension = 1.0;  // toe band 0.2 mm
  ElasticCablePlant plant(model, o);
  const VectorX q = test::random_q(rng, model.nq, 0.2), v = VectorX::Zero(model.nq);
  MatrixX u = test::displacements(model, q);
  u(0, 0) -= 2e-3;  // stretched 2 mm: k (e - b/2) = 20 N - 1 N
  u(1, 0) += 2e-3;  // slack
  u(2, 0) -= 1e-4;  // in the toe: k e^2 / 2b = 0.25 N
  u(0, 1) -= 2e-4;  // at its end: T_toe
  plant.reset(0.0, q, v, u);
  const MatrixX T = plant.tensions();
  EXPECT_NEAR(T(0, 0), 19.0, 1e-9);
  EXPECT_EQ(T(1, 0), 0.0);
  EXPECT_NEAR(T(2, 0), 0.25, 1e-9);
  EXPECT_NEAR(T(0, 1), 1.0, 1e-9);
  EXPECT_TRUE(near(plant.elongations(), test::displacements(model, q) - u, 1e-15));
}

TEST_F(PlantTest, SettlesToTheStaticShapeOfItsCables) {
  // held motors: the tail comes to rest where statics with the same tensions holds it
  PlantOptions o;
  o.stiffness = 5e4;
  ElasticCablePlant plant(model, o);
  StaticSolver solver(model);
  const MatrixX u = MatrixX::Constant(3, model.n_segments, 0.0);
  const StaticResult s = solver.solve(u);
  ASSERT_TRUE(s.converged);
  plant.reset(0.0, s.q, VectorX::Zero(model.nq), u);
  VectorX knots(2);
  MatrixX uu(2, u.size());
  uu.row(0) = uu.row(1) = Eigen::Map<const MatrixX>(u.data(), 1, u.size());
  for (int k = 1; k <= 40; ++k) {
    knots << 0.1 * (k - 1), 0.1 * k;
    plant.advance(0.1 * k, knots, uu);
  }
  EXPECT_LT(plant.v().cwiseAbs().maxCoeff(), 1e-5);
  // at rest the plant's joint rows are the static rows with its own tensions
  TailData d(model);
  VectorX rows(model.nq);
  static_forces(model, d, plant.q(), plant.tensions(), rows, nullptr);
  EXPECT_LT(rows.cwiseAbs().maxCoeff(), 1e-6);
  // and its cables are stretched by T / k + b / 2 beyond the toe
  const MatrixX e = plant.elongations(), T = plant.tensions();
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < 3; ++j)
      if (T(j, k) > o.toe_tension) {
        EXPECT_NEAR(e(j, k), T(j, k) / o.stiffness + 0.5 * o.toe_band(), 1e-9);
      }
}

TEST_F(PlantTest, BadInputIsRefused) {
  ElasticCablePlant plant(model);
  VectorX knots(2);
  knots << 0.0, 0.1;
  EXPECT_THROW(plant.advance(0.1, knots, MatrixX::Zero(2, 6)), std::logic_error);
  plant.reset(0.0, VectorX::Zero(model.nq), VectorX::Zero(model.nq), MatrixX::Zero(3, 2));
  EXPECT_THROW(plant.advance(0.2, knots, MatrixX::Zero(2, 6)), std::invalid_argument);  // knots end early
  EXPECT_THROW(plant.advance(0.1, knots, MatrixX::Zero(2, 5)), std::invalid_argument);
  EXPECT_THROW(plant.advance(0.0, knots, MatrixX::Zero(2, 6)), std::invalid_argument);
  PlantOptions bad;
  bad.stiffness = -1;
  EXPECT_THROW(ElasticCablePlant(model, bad), std::invalid_argument);
}

}  // namespace
}  // namespace usrt
