// Capstan friction of the cables (docs/model.md section 10): wrap angles recomputed from the hole
// positions, the capstan law, the joint rows against virtual work, every derivative against
// central differences, and mu = 0 as the frictionless model bit for bit.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "fixture.hpp"
#include "usrt/body_wrench.hpp"
#include "usrt/cable_friction.hpp"
#include "usrt/simulator.hpp"
#include "usrt/statics.hpp"
#include "usrt/tail_dae.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

Parameters with_friction(double mu) {
  Parameters p;
  p.mu_cable = mu;
  return p;
}

// the holes h_{i,j} = d_i + R_i r_hl (cos a_j, sin a_j, 0) in the global frame, from the chain
Eigen::Vector3d hole(const TailModel& m, const TailData& d, int i, int j) {
  return d.d[i] + d.R[i] * (m.params.r_hl * m.hole_dir[j]);
}

// psi_{i,j}, i = 0..n-1, from the hole positions alone
std::vector<std::array<double, 3>> wrap_angles_from_holes(const TailModel& m, const TailData& d) {
  std::vector<std::array<double, 3>> psi(m.n);
  for (int j = 0; j < 3; ++j) {
    std::vector<Eigen::Vector3d> u(m.n + 1);  // u[i] = (h_{i-1} - h_i) / |.|
    for (int i = 1; i <= m.n; ++i) u[i] = (hole(m, d, i - 1, j) - hole(m, d, i, j)).normalized();
    psi[0][j] = std::acos(std::clamp(u[1].dot(-Eigen::Vector3d::UnitZ()), -1.0, 1.0));
    for (int i = 1; i < m.n; ++i) psi[i][j] = std::acos(std::clamp(u[i + 1].dot(u[i]), -1.0, 1.0));
  }
  return psi;
}

MatrixX rates_of(double pitch, double yaw) {
  MatrixX r(3, 2);
  r << pitch, -yaw, yaw, 0.5 * pitch, -pitch, 2.0 * yaw;
  return r;
}

}  // namespace

TEST(CableFriction, WrapAnglesAndCapstanLawFromTheHoles) {
  const TailModel m{with_friction(0.15)};
  TailData d(m);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.4);
    forward_position(m, d, q);
    const MatrixX rate = rates_of(-3e-3, 1.5e-3);
    forward_cable_friction(m, d, rate);
    const auto psi = wrap_angles_from_holes(m, d);
    for (int i = 0; i < m.n; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(d.friction.psi[i][j], psi[i][j], 1e-12) << "disk " << i << " cable " << j;
    MatrixX T(3, 2);
    T << 3.0, 1.0, 0.5, 7.0, 2.0, 4.0;
    MatrixX motor(3, 2), chord(6, m.n);
    motor_tensions(m, d, T, motor);
    chord_tensions(m, d, T, chord);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        const double s = -std::tanh(rate(j, k) / m.params.v_eps);
        double sum = 0.0;
        for (int i = m.seg_end[k] - 1; i >= 0; --i) {
          sum += psi[i][j];
          const double expected = T(j, k) * std::exp(s * 0.15 * sum);
          if (i == 0) EXPECT_NEAR(motor(j, k), expected, 1e-12 * expected) << "cable " << j << " segment " << k;
          else EXPECT_NEAR(chord(3 * k + j, i - 1), expected, 1e-12 * expected) << "chord " << i;
        }
        EXPECT_EQ(chord(3 * k + j, m.seg_end[k] - 1), T(j, k)) << "the tie-off chord carries T";
        for (int i = m.seg_end[k] + 1; i <= m.n; ++i) EXPECT_TRUE(std::isnan(chord(3 * k + j, i - 1)));
      }
  }
}

namespace {

// T with cable c (bit c of mask, c = 3k + j) slack: the 64 slack patterns of a tail's six cables
MatrixX tensions_slack(int mask) {
  MatrixX T(3, 2);
  T << 3.0, 1.0, 0.5, 6.0, 2.0, 4.0;
  for (int c = 0; c < 6; ++c)
    if (mask >> c & 1) T(c % 3, c / 3) = 0.0;
  return T;
}

// cable rates: every cable sliding at full speed (the segments' cables j alike or opposed,
// so that the passes share a hole's gains between segments or not) or near a standstill, and
// a still one
std::vector<MatrixX> rate_patterns() {
  MatrixX full = MatrixX::Constant(3, 2, -0.05), opposed = full, slow = rates_of(4e-4, -7e-4);
  opposed.col(1) *= -1.0;
  slow(1, 1) = 0.0;
  return {full, opposed, slow};
}

}  // namespace

TEST(CableFriction, OutputsMotorTensionsFromTheChordsAlone) {
  const TailModel m{with_friction(0.15)};
  TailData d(m), light(m), outputs(m);
  std::mt19937 rng(9);
  // bends up to 1.2 rad a joint: the wrap angles of a cable sum past pi (about 4.9 rad at 0.8)
  // and past 2 pi (about 7.2 rad)
  for (const double spread : {0.4, 0.8, 1.2}) {
    VectorX q = random_q(rng, m.nq, 0.1);
    for (int i = 1; i <= m.n; ++i) q[m.theta(i)] += spread;
    const VectorX qd = random_q(rng, m.nq, 0.05);
    MatrixX rate(3, 2), full(3, 2), fast(3, 2);
    forward_position(m, d, q);
    cable_rates(m, d, qd, rate);
    forward_cable_friction(m, d, rate);
    double largest_wrap = 0.0;
    for (int r = 0; r < 6; ++r) largest_wrap = std::max(largest_wrap, d.friction.wrap(r, 0));
    if (spread > 0.5) EXPECT_GT(largest_wrap, spread > 1.0 ? 2.0 * M_PI : M_PI);
    for (int mask = 0; mask < 64; ++mask) {
      const MatrixX T = tensions_slack(mask);
      motor_tensions(m, d, T, full);
      motor_tensions_at(m, light, q, qd, T, fast);
      EXPECT_TRUE(near(fast, full, 1e-14)) << "slack cables " << mask;
      for (int c = 0; c < 6; ++c)
        if (mask >> c & 1) EXPECT_EQ(fast(c % 3, c / 3), 0.0);
      if (mask == 0) EXPECT_GT((full - T).cwiseAbs().maxCoeff(), 1e-3);
      // the outputs' one pass: the same motor tensions and, from its chords, the displacements
      // of cable_displacements_from_trig exactly; the data at another shape and the outputs
      // NaN before it, so that whatever it does not refresh shows
      MatrixX shared = MatrixX::Constant(3, 2, std::nan("")), delta = shared, lengths(3, 2);
      forward_kinematics(m, outputs, -q);
      motor_tensions_from_trig(m, outputs, -qd, tensions_slack(0), shared, &delta);
      shared.setConstant(std::nan(""));
      delta.setConstant(std::nan(""));
      forward_kinematics(m, outputs, q);
      motor_tensions_from_trig(m, outputs, qd, T, shared, &delta);
      cable_displacements_from_trig(m, outputs, lengths);
      EXPECT_TRUE(near(shared, full, 1e-14)) << "slack cables " << mask;
      EXPECT_EQ(delta, lengths) << "slack cables " << mask;
    }
  }
}

// A run's outputs, each sample against the stages run afresh at its (q, v, v', T): the
// displacements, the motor tensions (the whole friction stage) and the body wrench; one
// sample's pass must not lean on what an earlier one left. With and without friction, on a
// bend and return whose cables go slack and are taken up again.
TEST(CableFriction, ARunsOutputsAreThoseOfTheirStates) {
  const VectorX t = VectorX::LinSpaced(201, 0.0, 1.0);
  MatrixX q_des = MatrixX::Zero(201, 12);
  for (int s = 0; s < 201; ++s)
    q_des.rightCols(6).row(s).setConstant((5.0 + 15.0 * std::pow(std::sin(M_PI * t[s]), 2)) * M_PI / 180.0);
  const Trajectory trajectory = Trajectory::joint_angles(t, q_des);
  for (const double mu : {0.0, 0.15}) {
    const TailModel m{with_friction(mu)};
    Simulator sim(m);
    const SimulationResult res = sim.simulate(trajectory, t);
    ASSERT_EQ(res.outputs, 201);
    EXPECT_GE(res.events.size(), 2u) << "cables go slack and are taken up";
    TailData d(m);
    MatrixX delta(3, 2), rate(3, 2), motor(3, 2);
    double least_gain = 1.0, largest_gain = 1.0;
    for (int s = 0; s < res.outputs; ++s) {
      const VectorX q = res.q.row(s).transpose(), v = res.v.row(s).transpose(), vdot = res.vdot.row(s).transpose();
      const MatrixX T = Eigen::Map<const MatrixX>(res.T.row(s).eval().data(), 3, 2);
      forward_position(m, d, q);
      forward_velocity(m, d, v);
      forward_acceleration(m, d, vdot);
      cable_displacements_from_trig(m, d, delta);
      EXPECT_EQ(res.delta.row(s).transpose(), Eigen::Map<const VectorX>(delta.data(), 6)) << "sample " << s;
      EXPECT_EQ(res.body_wrench.row(s).transpose(), body_wrench(m, d)) << "sample " << s;
      const MatrixX motor_T = Eigen::Map<const MatrixX>(res.motor_T.row(s).eval().data(), 3, 2);
      if (mu == 0.0) {
        EXPECT_EQ(motor_T, T) << "sample " << s;
        continue;
      }
      cable_rates(m, d, v, rate);
      forward_cable_friction(m, d, rate);
      motor_tensions(m, d, T, motor);
      EXPECT_TRUE(near(motor_T, motor, 1e-13)) << "sample " << s;
      for (int c = 0; c < 6; ++c)
        if (T(c % 3, c / 3) > 0.1) {
          least_gain = std::min(least_gain, motor(c % 3, c / 3) / T(c % 3, c / 3));
          largest_gain = std::max(largest_gain, motor(c % 3, c / 3) / T(c % 3, c / 3));
        }
    }
    if (mu > 0.0) {  // pulled in and paid out: the motors' tensions above and below the tie-offs'
      EXPECT_GT(largest_gain, 1.05);
      EXPECT_LT(least_gain, 0.95);
    }
  }
}

// The residuals' passes compute the gains of the cables that pull only: their joint rows
// (statics and the DAE) are those of the whole stage, as the Jacobian's pass computes it.
TEST(CableFriction, ResidualPassesWithSlackCablesMatchTheWholeStage) {
  const TailModel m{with_friction(0.15)}, m0{Parameters()};
  TailData lean(m), whole(m), d0(m0);
  TailDae dae(m);
  std::mt19937 rng(21);
  const int nq = m.nq, n = dae.size();
  for (int trial = 0; trial < 2; ++trial) {
    const VectorX q = random_q(rng, nq, 0.35), v = random_q(rng, nq, 0.05), vdot = random_q(rng, nq, 1.0);
    MatrixX K(nq, nq), Jf(6, nq), J(6, nq), rate(3, 2);
    for (const MatrixX& commanded : rate_patterns())
      for (int mask = 0; mask < 64; ++mask) {
        const MatrixX T = tensions_slack(mask);
        // statics: the residual's pass against the Jacobian's (every cable, with gradients),
        // the lean one after a pass elsewhere, so that whatever it did not compute is wrong
        VectorX rows(nq), rows_whole(nq);
        const MatrixX elsewhere = -commanded;
        static_forces(m, lean, -q, tensions_slack(0), rows, nullptr, &elsewhere);
        static_forces(m, lean, q, T, rows, nullptr, &commanded);
        static_forces(m, whole, q, T, rows_whole, &K, &commanded);
        EXPECT_TRUE(near(rows, rows_whole, 1e-14)) << "statics, slack cables " << mask;
        // the DAE at the cables' rates J v: its rows against the frictionless ones with
        // -J^T T taken out and -J_f^T T of the whole stage put in
        VectorX y(n), yp = VectorX::Zero(n), F(n), rows0(nq);
        y << q, v, Eigen::Map<const VectorX>(T.data(), 6);
        yp.head(nq) = v;
        yp.segment(nq, nq) = vdot;
        VectorX y_elsewhere = -y;
        y_elsewhere.tail(6) = Eigen::Map<const VectorX>(tensions_slack(0).data(), 6);
        dae.residual(y_elsewhere, yp, F);
        dae.residual(y, yp, F);
        joint_equations(m0, d0, q, v, vdot, T, rows0);
        cable_jacobian(m0, d0, J);
        forward_position(m, whole, q);
        cable_rates(m, whole, v, rate);
        forward_cable_friction(m, whole, rate);
        friction_cable_jacobian(m, whole, Jf);
        const VectorX t = Eigen::Map<const VectorX>(T.data(), 6);
        EXPECT_TRUE(near(F.segment(nq, nq), rows0 + J.transpose() * t - Jf.transpose() * t, 1e-12))
            << "dynamics, slack cables " << mask;
      }
  }
  // what the lean pass left out is refused, not read: a cable it had slack, a whole J_f
  MatrixX T = tensions_slack(0b000101), motor(3, 2);
  VectorX rows(nq);
  static_forces(m, lean, VectorX::Zero(nq), T, rows, nullptr, &rate_patterns()[0]);
  forward_motor_gains(m, lean);
  motor_tensions(m, lean, T, motor);
  EXPECT_EQ(motor(0, 0), 0.0);
  MatrixX Jf(6, nq);
  EXPECT_THROW(friction_cable_jacobian(m, lean, Jf), std::logic_error);
  EXPECT_THROW(motor_tensions(m, lean, tensions_slack(0), motor), std::logic_error);
  EXPECT_THROW(add_friction_cable_forces(m, lean, tensions_slack(0), rows), std::logic_error);
}

TEST(CableFriction, TheResidualsPassLeavesTheMotorsGainsForLater) {
  const TailModel m{with_friction(0.15)};
  TailData d(m), lean(m);
  std::mt19937 rng(4);
  const VectorX q = random_q(rng, m.nq, 0.4);
  MatrixX T(3, 2), rate = rates_of(0.02, -0.01), full(3, 2), later(3, 2);
  T << 3.0, 1.0, 0.5, 6.0, 2.0, 4.0;
  rate(1, 1) = 0.0;  // a still cable: its gains are 1
  VectorX rows(m.nq), rows_lean(m.nq);
  static_forces(m, d, q, T, rows, nullptr, &rate);
  static_forces(m, lean, q, T, rows_lean, nullptr, &rate);
  EXPECT_EQ(rows, rows_lean);
  EXPECT_THROW(motor_tensions(m, lean, T, later), std::logic_error);
  forward_motor_gains(m, lean);
  motor_tensions(m, lean, T, later);
  forward_cable_friction(m, d, rate);  // the whole stage at once
  motor_tensions(m, d, T, full);
  EXPECT_TRUE(near(later, full, 1e-14));
  EXPECT_GT((full - T).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(later(1, 1), T(1, 1));  // the still cable
  for (int j = 0; j < 3; ++j) EXPECT_EQ(lean.friction.psi[0][j], d.friction.psi[0][j]);
}

TEST(CableFriction, SingleWrapIsTheCapstanEquation) {
  // one link, one segment: the cable bends only where it leaves disk 0 for its motor
  Parameters p;
  p.mass = {0.075};
  p.inertia = {p.inertia[0]};
  p.k_ex = {700.8};
  p.k_cp = {p.k_cp[0]};
  p.c_dmp = {0.1};
  p.tie_off = {1};
  p.mu_cable = 0.2;
  const TailModel m{p};
  TailData d(m);
  VectorX q(2);
  q << 0.3, -0.2;
  forward_position(m, d, q);
  double theta[3];
  for (int j = 0; j < 3; ++j) theta[j] = std::acos(-(hole(m, d, 0, j) - hole(m, d, 1, j)).normalized().z());
  MatrixX rate(3, 1), T(3, 1), motor(3, 1);
  rate << 0.0, -1.0, 1.0;  // still, pulled in, paid out (1000 v_eps: tanh = 1 to double precision)
  T << 5.0, 5.0, 5.0;
  forward_cable_friction(m, d, rate);
  motor_tensions(m, d, T, motor);
  EXPECT_EQ(motor(0), 5.0);
  EXPECT_NEAR(motor(1), 5.0 * std::exp(0.2 * theta[1]), 1e-13);
  EXPECT_NEAR(motor(2), 5.0 * std::exp(-0.2 * theta[2]), 1e-13);
  EXPECT_GT(theta[1], 0.05);
  EXPECT_GT(theta[2], 0.05);
}

TEST(CableFriction, RowsBreakVirtualWorkByExactlyTheChordTensions) {
  const TailModel m{with_friction(0.12)}, m0{Parameters()};
  TailData d(m), d0(m0);
  std::mt19937 rng(5);
  const VectorX q = random_q(rng, m.nq, 0.3);
  MatrixX T(3, 2);
  T << 4.0, 0.0, 1.0, 6.0, 0.0, 2.5;
  const MatrixX rate = rates_of(-2e-3, 4e-4);
  VectorX f(m.nq), f0(m0.nq);
  static_forces(m, d, q, T, f, nullptr, &rate);
  static_forces(m0, d0, q, T, f0, nullptr);
  // frictionless: -J^T T (virtual work); with friction the difference is the chords' extra
  // tensions, T_i - T, on their own chord gradients, T_i from the holes' wrap angles
  VectorX unloaded(m0.nq);
  static_forces(m0, d0, q, MatrixX::Zero(3, 2), unloaded, nullptr);
  MatrixX J(6, m.nq);
  cable_jacobian(m0, d0, J);
  EXPECT_TRUE(near(f0 - unloaded, -J.transpose() * Eigen::Map<const VectorX>(T.data(), 6), 1e-12));
  const auto psi = wrap_angles_from_holes(m0, d0);
  VectorX extra = VectorX::Zero(m.nq);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j) {
      const double s = -std::tanh(rate(j, k) / m.params.v_eps);
      double sum = 0.0;
      for (int i = m.seg_end[k]; i >= 1; --i) {
        if (i < m.seg_end[k]) sum += psi[i][j];
        const double Ti = T(j, k) * std::exp(s * 0.12 * sum);
        const Vector2& g = d0.sub[i].chords.dell[j];
        extra[m.phi(i)] -= (Ti - T(j, k)) * g[0];
        extra[m.theta(i)] -= (Ti - T(j, k)) * g[1];
      }
    }
  EXPECT_TRUE(near(f, f0 + extra, 1e-12));
  EXPECT_GT(extra.cwiseAbs().maxCoeff(), 1e-3) << "the friction terms are not negligible here";
}

TEST(CableFriction, StaticStiffnessAndTensionColumnsMatchFiniteDifferences) {
  const TailModel m{with_friction(0.18)};
  TailData d(m);
  std::mt19937 rng(7);
  MatrixX T(3, 2);
  T << 2.0, 3.0, 0.0, 1.5, 4.0, 0.7;
  for (int trial = 0; trial < 4; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.35);
    const MatrixX rate = rates_of(trial % 2 ? -8e-4 : 5e-4, 3e-4);
    VectorX f(m.nq);
    MatrixX K(m.nq, m.nq);
    static_forces(m, d, q, T, f, &K, &rate);
    auto rows = [&](const VectorX& x) {
      VectorX out(m.nq);
      static_forces(m, d, x, T, out, nullptr, &rate);
      return out;
    };
    EXPECT_TRUE(near(K, central_difference(rows, q), 1e-6)) << "trial " << trial;
    // minus the rows' derivative in T is J_f (every cable's gains: the Jacobian's pass)
    static_forces(m, d, q, T, f, &K, &rate);
    MatrixX Jf(6, m.nq);
    friction_cable_jacobian(m, d, Jf);
    VectorX t0 = Eigen::Map<const VectorX>(T.data(), 6);
    auto in_T = [&](const VectorX& t) {
      VectorX out(m.nq);
      static_forces(m, d, q, Eigen::Map<const MatrixX>(t.data(), 3, 2), out, nullptr, &rate);
      return out;
    };
    EXPECT_TRUE(near(-Jf.transpose(), central_difference(in_T, t0), 1e-7));
  }
}

TEST(CableFriction, DaeJacobianMatchesFiniteDifferencesThroughTheSlidingDirection) {
  const TailModel m{with_friction(0.15)};
  TailDae dae(m);
  std::mt19937 rng(3);
  const int n = dae.size(), nq = m.nq;
  VectorX y(n), yp(n);
  y.head(nq) = random_q(rng, nq, 0.3);
  y.segment(nq, nq) = random_q(rng, nq, 0.02);  // cable rates ~ v_eps: the tanh's steep part
  yp = random_q(rng, n, 1.0);
  const double cj = 37.0;
  MatrixX jac(n, n);
  // slack cables (the residuals' passes leave their gains out): two in one segment, cable 1
  // of segment 1 with cable 3 of segment 2, cable 1 of both, none
  for (const int slack : {0b100010, 0b100001, 0b001001, 0}) {
    y.tail(6) = Eigen::Map<const VectorX>(tensions_slack(slack).data(), 6);
    dae.jacobian(y, yp, cj, jac);
    MatrixX rate(3, 2);
    cable_rates(m, dae.data(), y.segment(nq, nq), rate);
    EXPECT_GT(rate.cwiseAbs().maxCoeff(), 0.2 * m.params.v_eps);
    auto F = [&](const VectorX& x) {
      VectorX out(n);
      dae.residual(x, yp, out);
      return VectorX(out.head(2 * nq));
    };
    auto Fp = [&](const VectorX& x) {
      VectorX out(n);
      dae.residual(y, x, out);
      return VectorX(out.head(2 * nq));
    };
    const MatrixX expected = central_difference(F, y, 1e-7) + cj * central_difference(Fp, yp, 1e-7);
    EXPECT_TRUE(near(jac.topRows(2 * nq), expected, 1e-5)) << "slack cables " << slack;
  }
}

TEST(CableFriction, StillCablesTakeTheFrictionlessDistribution) {
  const TailModel m{with_friction(0.2)}, m0{Parameters()};
  StaticSolver s(m), s0(m0);
  VectorX q = VectorX::Zero(m.nq);
  for (int i = 1; i <= m.n; ++i) q[m.theta(i)] = 0.2;
  const MatrixX delta = displacements(m0, q);
  const StaticResult r = s.solve(delta, &q), r0 = s0.solve(delta, &q);
  ASSERT_TRUE(r.physical && r0.physical);
  EXPECT_TRUE(near(r.q, r0.q, 1e-10));
  EXPECT_TRUE(near(r.T, r0.T, 1e-8));
  EXPECT_TRUE(near(r.motor_tensions, r.T, 0.0));
}

TEST(CableFriction, SolvedShapesFollowTheCapstanLawPulledAndPaidOut) {
  const TailModel m{with_friction(0.15)};
  StaticSolver s(m);
  VectorX q = VectorX::Zero(m.nq);
  for (int i = 1; i <= m.n; ++i) q[m.theta(i)] = 0.25;
  const MatrixX delta = displacements(m, q);
  TailData d(m);
  for (const double sign : {-1.0, 1.0}) {  // pulled in, paid out: s = +1, -1
    const MatrixX rate = MatrixX::Constant(3, 2, sign * 0.05);
    const StaticResult r = s.solve(delta, &q, nullptr, nullptr, &rate);
    ASSERT_TRUE(r.physical);
    forward_position(m, d, r.q);
    const auto psi = wrap_angles_from_holes(m, d);
    int checked = 0;
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        if (!(r.taut[k] >> j & 1) || r.T(j, k) < 1e-6) continue;
        double sum = 0.0;
        for (int i = 0; i < m.seg_end[k]; ++i) sum += psi[i][j];
        EXPECT_NEAR(r.motor_tensions(j, k) / r.T(j, k), std::exp(-sign * 0.15 * sum), 1e-12);
        ++checked;
      }
    EXPECT_EQ(checked, 4);
  }
}

// a bend from 5 to 20 deg of yaw per joint and back, statically, with the commanded rates
struct BendAndReturn {
  MatrixX delta, rate;  // steps x 6
};
BendAndReturn bend_and_return(const TailModel& m, int steps) {
  BendAndReturn b{MatrixX(steps, 6), MatrixX(steps, 6)};
  TailData d(m);
  MatrixX J(6, m.nq);
  for (int s = 0; s < steps; ++s) {
    const double t = double(s) / (steps - 1), deg = M_PI / 180.0;
    VectorX q = VectorX::Zero(m.nq), qd = VectorX::Zero(m.nq);
    for (int i = 1; i <= m.n; ++i) {
      q[m.theta(i)] = deg * (5.0 + 15.0 * std::pow(std::sin(M_PI * t), 2));
      qd[m.theta(i)] = deg * 15.0 * M_PI * std::sin(2.0 * M_PI * t);
    }
    const MatrixX delta = displacements(m, d, q);
    cable_jacobian(m, d, J);
    b.delta.row(s) = Eigen::Map<const VectorX>(delta.data(), 6).transpose();
    b.rate.row(s) = (J * qd).transpose();
  }
  return b;
}

// -sum T_mot d delta over the cycle (trapezoids): the work the motors do on the tail
double motor_work(const StaticTrajectory& tr, const MatrixX& delta) {
  double w = 0.0;
  for (Eigen::Index s = 1; s < delta.rows(); ++s)
    w -= 0.5 * (tr.motor_T.row(s) + tr.motor_T.row(s - 1)).dot(delta.row(s) - delta.row(s - 1));
  return w;
}

// the path solved without friction and with it, each from a cold first step
std::pair<StaticTrajectory, StaticTrajectory> solve_both(const TailModel& m0, const TailModel& m,
                                                         const BendAndReturn& path) {
  StaticSolver s0(m0), s(m);
  const Eigen::Ref<const MatrixX> rate(path.rate);
  return {s0.solve_trajectory(path.delta, nullptr, nullptr, nullptr, &rate),
          s.solve_trajectory(path.delta, nullptr, nullptr, nullptr, &rate)};
}

TEST(CableFriction, AClosedCycleDissipatesWithFrictionOnly) {
  const TailModel m0{Parameters()}, m{with_friction(0.15)};
  const BendAndReturn path = bend_and_return(m0, 401);
  const auto [frictionless, friction] = solve_both(m0, m, path);
  ASSERT_EQ(frictionless.failed_steps, 0);
  ASSERT_EQ(friction.failed_steps, 0);
  double pulled = 0.0;  // the scale: the work the motors put in on the way out
  for (Eigen::Index st = 1; st <= path.delta.rows() / 2; ++st)
    pulled -= 0.5 * (frictionless.motor_T.row(st) + frictionless.motor_T.row(st - 1))
                        .dot(path.delta.row(st) - path.delta.row(st - 1));
  EXPECT_GT(pulled, 1e-3);
  EXPECT_LT(std::abs(motor_work(frictionless, path.delta)), 1e-3 * pulled) << "conservative without friction";
  EXPECT_GT(motor_work(friction, path.delta), 0.05 * pulled) << "friction dissipates";
  // hysteresis: at the same shape on the way out and back the motors pull harder going out
  const Eigen::Index a = 100, b = path.delta.rows() - 1 - a;  // mirror instants, the same commanded shape
  EXPECT_LT((path.delta.row(a) - path.delta.row(b)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(friction.motor_T.row(a).sum(), friction.motor_T.row(b).sum());
  EXPECT_NEAR(frictionless.motor_T.row(a).sum(), frictionless.motor_T.row(b).sum(), 1e-9);
}

// The chord Newton keeps its factored Jacobian while each step cuts the residual fourfold;
// the reversal turns every cable's sliding direction over, and a Jacobian kept from before it
// would crawl through the steps after it (each still cutting fourfold): the solver
// refactors instead, so the return costs about what it costs without friction.
TEST(CableFriction, AReversalRefreshesTheKeptJacobian) {
  const TailModel m0{Parameters()}, m{with_friction(0.15)};
  const BendAndReturn path = bend_and_return(m0, 401);
  const auto [frictionless, friction] = solve_both(m0, m, path);
  ASSERT_EQ(friction.failed_steps, 0);
  const Eigen::Index half = path.delta.rows() / 2;
  auto after_reversal = [&](const StaticTrajectory& tr) { return tr.iterations.tail(half).sum(); };
  EXPECT_LE(after_reversal(friction), 1.05 * after_reversal(frictionless));
  // the answers are the converged ones: each step again from a cold start agrees
  for (const Eigen::Index st : {half - 2, half, half + 3, half + 20}) {
    MatrixX delta(3, 2), r(3, 2);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        delta(j, k) = path.delta(st, 3 * k + j);
        r(j, k) = path.rate(st, 3 * k + j);
      }
    StaticSolver cold(m);
    const VectorX q0 = friction.q.row(st - 1).transpose();
    const StaticResult c = cold.solve(delta, &q0, nullptr, nullptr, &r);
    ASSERT_TRUE(c.physical);
    EXPECT_TRUE(near(c.q, friction.q.row(st).transpose(), 1e-8)) << "step " << st;
  }
}

TEST(CableFriction, ZeroFrictionIsTheFrictionlessModelBitForBit) {
  const TailModel m{Parameters()};
  StaticSolver s(m);
  VectorX q = VectorX::Zero(m.nq);
  for (int i = 1; i <= m.n; ++i) q[m.theta(i)] = 0.2;
  const MatrixX delta = displacements(m, q);
  const MatrixX rate = MatrixX::Constant(3, 2, -0.05);
  const StaticResult a = s.solve(delta), b = s.solve(delta, nullptr, nullptr, nullptr, &rate);
  ASSERT_TRUE(a.physical);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.T, b.T);
  EXPECT_EQ(a.motor_tensions, a.T);
  EXPECT_EQ(a.iterations, b.iterations);
}
