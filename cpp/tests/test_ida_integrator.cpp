// The IDA integrator against a DAE with a closed-form solution: x' = -x, 0 = z - x^2, so
// x = x0 e^-t and z = x^2. Accuracy, roots, the Jacobian reuse, and the shells around the
// callbacks: a NaN is retried, an exception becomes an IdaError naming the call and keeping
// the message, never crossing IDA's C code.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "usrt/ida_integrator.hpp"

using namespace usrt;

namespace {

struct Decay : DaeSystem {
  double throw_after = INFINITY;  // the residual throws past this time
  double nan_once_after = INFINITY;  // one NaN residual past this time
  int nans = 0, reformed = 0, fresh = 0;
  void residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) override {
    if (t > throw_after) throw std::runtime_error("boom at the residual");
    F[0] = yp[0] + y[0];
    F[1] = y[1] - y[0] * y[0];
    if (t > nan_once_after && nans == 0) {
      ++nans;
      F[0] = NAN;
    }
  }
  void jacobian(double, const VectorX& y, const VectorX&, double cj, Eigen::Ref<MatrixX> J) override {
    ++fresh;
    J << 1.0 + cj, 0.0, -2.0 * y[0], 1.0;
    last_y0 = y[0];
  }
  void reform_jacobian(double cj, Eigen::Ref<MatrixX> J) override {
    ++reformed;
    J << 1.0 + cj, 0.0, -2.0 * last_y0, 1.0;
  }
  void roots(double, const Eigen::Ref<const VectorX>& y, double* g) override { g[0] = y[0] - 0.5; }
  double last_y0 = 0;
};

IdaSettings settings(int roots = 0, long reuse = 0) {
  IdaSettings s;
  s.size = 2;
  s.algebraic = {{1, 2}};
  s.rtol = 1e-9;
  s.atol = 1e-12;
  s.max_steps = 5000;
  s.roots = roots;
  s.jacobian_reuse_steps = reuse;
  return s;
}

VectorX start() { return VectorX((VectorX(2) << 1.0, 1.0).finished()); }
VectorX start_rate() { return VectorX((VectorX(2) << -1.0, -2.0).finished()); }

}  // namespace

TEST(IdaIntegrator, FollowsTheClosedForm) {
  Decay dae;
  IdaIntegrator ida(dae, settings(), 0.0, start(), start_rate());
  EXPECT_NEAR(ida.advance(1.0), 1.0, 1e-12);
  EXPECT_NEAR(ida.y()[0], std::exp(-1.0), 1e-7);
  EXPECT_NEAR(ida.y()[1], std::exp(-2.0), 1e-7);
  const IntegratorStats s = ida.stats();
  EXPECT_GT(s.steps, 10);
  EXPECT_EQ(s.jacobian_evals, dae.fresh);
  EXPECT_EQ(s.matrix_setups, dae.fresh);
}

TEST(IdaIntegrator, FindsTheRootAndRestarts) {
  Decay dae;
  IdaIntegrator ida(dae, settings(1), 0.0, start(), start_rate());
  double t = 0.0;
  bool root = false;
  while (!root && t < 2.0) root = ida.step(2.0, t);
  ASSERT_TRUE(root);
  EXPECT_NEAR(t, std::log(2.0), 1e-8);
  EXPECT_NE(ida.roots_found()[0], 0);
  // restart from the state there, the counters over again
  ida.restart(t, 1e-3 * ida.last_step());
  EXPECT_EQ(ida.stats().steps, 0);
  ida.set_stop_time(1.5);
  EXPECT_NEAR(ida.advance(1.5), 1.5, 1e-12);
  EXPECT_NEAR(ida.interpolate(1.5)[0], std::exp(-1.5), 1e-7);
}

TEST(IdaIntegrator, ReusesTheJacobianForNewCj) {
  Decay dae;
  IdaIntegrator ida(dae, settings(0, 20), 0.0, start(), start_rate());
  ida.advance(1.0);
  EXPECT_NEAR(ida.y()[0], std::exp(-1.0), 1e-7);
  const IntegratorStats s = ida.stats();
  EXPECT_GT(dae.reformed, 0);
  EXPECT_EQ(s.jacobian_evals, dae.fresh);
  EXPECT_EQ(s.matrix_setups, dae.fresh + dae.reformed);
}

TEST(IdaIntegrator, ANanIsRetriedWithASmallerStep) {
  Decay dae;
  dae.nan_once_after = 0.3;
  IdaIntegrator ida(dae, settings(), 0.0, start(), start_rate());
  ida.advance(1.0);
  EXPECT_EQ(dae.nans, 1);
  EXPECT_NEAR(ida.y()[0], std::exp(-1.0), 1e-7);
}

TEST(IdaIntegrator, AnExceptionStopsTheStepAndIsReported) {
  Decay dae;
  dae.throw_after = 0.5;
  IdaIntegrator ida(dae, settings(), 0.0, start(), start_rate());
  try {
    ida.advance(1.0);
    FAIL() << "no IdaError";
  } catch (const IdaError& e) {
    EXPECT_EQ(e.call, "IDASolve");
    EXPECT_EQ(e.flag, "IDA_RES_FAIL");
    EXPECT_LE(e.t, 0.5 + 1e-12);
    EXPECT_NE(std::string(e.what()).find("boom at the residual"), std::string::npos) << e.what();
  }
}

TEST(IdaIntegrator, BadSettingsNameTheCall) {
  Decay dae;
  IdaSettings s = settings();
  s.rtol = -1.0;
  try {
    IdaIntegrator ida(dae, s, 0.0, start(), start_rate());
    FAIL() << "no IdaError";
  } catch (const IdaError& e) {
    EXPECT_EQ(e.call, "IDASStolerances");
    EXPECT_EQ(e.flag, "IDA_ILL_INPUT");
  }
}
