// Dynamic model: the spline, the generic inertia rows and their analytic derivatives, the
// chord acceleration, the DAE Jacobian against finite differences, and energy in a passive
// IDA run.
#include <cmath>
#include <string>

#include "dae_checks.hpp"
#include "fixture.hpp"
#include "inertia_ad.hpp"
#include "usrt/cable_acceleration.hpp"
#include "usrt/dynamics.hpp"
#include "usrt/inertia.hpp"
#include "usrt/inertia_derivatives.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/simulator.hpp"
#include "usrt/spline.hpp"

using namespace usrt;
using namespace usrt::test;

TEST(Spline, NotAKnotIsExactForCubics) {
  const int n = 9;
  VectorX t(n);
  for (int i = 0; i < n; ++i) t[i] = 0.1 * i + 0.02 * std::sin(3.0 * i);  // uneven spacing
  MatrixX y(n, 2);
  auto f = [](double x) { return 2.0 - x + 3.0 * x * x - 4.0 * x * x * x; };
  for (int i = 0; i < n; ++i) y.row(i) << f(t[i]), std::sin(t[i]);
  const CubicSpline s(t, y);
  VectorX v(2), d1(2), d2(2);
  for (double x : {0.0, 0.137, 0.41, 0.7777, t[n - 1]}) {
    s.evaluate(x, v, d1, d2);
    EXPECT_NEAR(v[0], f(x), 1e-12);
    EXPECT_NEAR(d1[0], -1.0 + 6.0 * x - 12.0 * x * x, 1e-11);
    EXPECT_NEAR(d2[0], 6.0 - 24.0 * x, 1e-10);
    EXPECT_NEAR(v[1], std::sin(x), 1e-4);
  }
  EXPECT_THROW(CubicSpline(VectorX::LinSpaced(3, 1.0, 0.0), MatrixX::Zero(3, 1)), std::invalid_argument);
}

// The interval a caller keeps between evaluations (an integrator's times, mostly in the same
// interval or the next) is only where the search starts: whatever it holds -- a time far
// back, exactly at a knot, outside the range, another spline's interval -- the interval
// found holds t and the values are the search's own.
TEST(Spline, AKeptIntervalGivesTheSearchsValues) {
  const int n = 9;
  VectorX t(n);
  for (int i = 0; i < n; ++i) t[i] = 0.1 * i + 0.02 * std::sin(3.0 * i);
  MatrixX y(n, 2);
  for (int i = 0; i < n; ++i) y.row(i) << std::sin(7.0 * t[i]), std::cos(5.0 * t[i]);
  const CubicSpline s(t, y);
  const CubicSpline longer(VectorX::LinSpaced(501, 0.0, 0.8), MatrixX::Ones(501, 2));
  VectorX v(2), d1(2), d2(2), v0(2), d10(2), d20(2);
  Eigen::Index kept = 0;
  longer.evaluate(0.79, v, d1, d2, &kept);
  EXPECT_EQ(kept, 493);  // past this spline's last interval
  const double times[] = {0.0, 0.05, 0.05, 0.06, t[3], t[3], 0.71, 0.02, t[1] - 1e-15, t[1], t[n - 1], -0.1, 0.9,
                          0.33, 0.34, 0.35, 0.455, t[n - 2], 0.2};
  for (const Eigen::Index start : {kept, Eigen::Index(-3), Eigen::Index(0)}) {
    kept = start;
    for (double x : times) {
      s.evaluate(x, v, d1, d2, &kept);
      s.evaluate(x, v0, d10, d20);
      ASSERT_GE(kept, 0);
      ASSERT_LE(kept, n - 2);
      if (kept > 0) {
        EXPECT_LE(t[kept], x) << "t = " << x;
      }
      if (kept < n - 2) {
        EXPECT_LT(x, t[kept + 1]) << "t = " << x;
      }
      EXPECT_EQ(v, v0) << "t = " << x;
      EXPECT_EQ(d1, d10) << "t = " << x;
      EXPECT_EQ(d2, d20) << "t = " << x;
    }
  }
}

TEST(Dynamics, GenericInertiaRowsEqualTheFastOnes) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(31);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 1.0), qd = random_q(rng, m.nq, 3.0), qdd = random_q(rng, m.nq, 30.0);
    forward_kinematics(m, d, q);
    forward_velocity(m, d, qd);
    forward_acceleration(m, d, qdd);
    VectorX fast = VectorX::Zero(m.nq);
    add_inertia_forces(m, d, fast);
    std::vector<double> qv(q.data(), q.data() + m.nq), qdv(qd.data(), qd.data() + m.nq), out(m.nq);
    inertia_rows_generic(m, qv, qdv, qdd, out);
    EXPECT_TRUE(near(Eigen::Map<const VectorX>(out.data(), m.nq), fast, 1e-13));
  }
}

TEST(Dynamics, InertiaRowDerivativesEqualAutoDiffAndFiniteDifferences) {
  using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  for (int links : {6, 4}) {
    Parameters p;
    if (links == 4) {  // a shorter tail with uneven, anisotropic bodies
      p.mass = {0.05, 0.08, 0.06, 0.03};
      p.inertia = {Eigen::Vector3d(4e-5, 6e-5, 2e-5), Eigen::Vector3d(7e-5, 3e-5, 5e-5),
                   Eigen::Vector3d(2e-5, 2e-5, 9e-5), Eigen::Vector3d(5e-5, 8e-5, 1e-5)};
      p.k_ex.resize(4);
      p.k_cp.resize(4);
      p.c_dmp.resize(4);
      p.tie_off = {2, 4};
    }
    const TailModel m{p};
    TailData d(m);
    const int nq = m.nq;
    std::mt19937 rng(43 + links);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorX q = random_q(rng, nq, 1.0), qd = random_q(rng, nq, 3.0), qdd = random_q(rng, nq, 30.0);
      forward_kinematics(m, d, q);
      MatrixX dq(nq, nq), dqd(nq, nq);
      inertia_row_derivatives(m, d, qd, qdd, dq, dqd);

      std::vector<AD> qa(nq), qda(nq), out(nq);
      for (int a = 0; a < nq; ++a) {
        qa[a] = AD(q[a], 2 * nq, a);
        qda[a] = AD(qd[a], 2 * nq, nq + a);
      }
      inertia_rows_generic(m, qa, qda, qdd, out);
      MatrixX ad(nq, 2 * nq);
      for (int r = 0; r < nq; ++r) ad.row(r) = out[r].derivatives().transpose();
      EXPECT_TRUE(near(dq, ad.leftCols(nq), 1e-11)) << links << " links, trial " << trial;
      EXPECT_TRUE(near(dqd, ad.rightCols(nq), 1e-11)) << links << " links, trial " << trial;

      auto rows = [&](const VectorX& qq, const VectorX& qqd) {
        forward_kinematics(m, d, qq);
        forward_velocity(m, d, qqd);
        forward_acceleration(m, d, qdd);
        VectorX r = VectorX::Zero(nq);
        add_inertia_forces(m, d, r);
        return r;
      };
      EXPECT_TRUE(near(dq, central_difference([&](const VectorX& x) { return rows(x, qd); }, q), 1e-5));
      EXPECT_TRUE(near(dqd, central_difference([&](const VectorX& x) { return rows(q, x); }, qd), 1e-5));
    }
  }
}

TEST(Dynamics, ChordAccelerationIsJqddPlusJdotQd) {
  const TailModel m{Parameters()};
  TailData d(m);
  std::mt19937 rng(37);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = random_q(rng, m.nq, 0.6), qd = random_q(rng, m.nq, 3.0), qdd = random_q(rng, m.nq, 30.0);
    forward_position(m, d, q, true);
    forward_velocity(m, d, qd);
    MatrixX J(6, m.nq);
    cable_jacobian(m, d, J);
    VectorX jd(6);
    cable_jdot_qdot(m, d, jd);
    const VectorX expected = J * qdd + jd;
    TailData local(m);  // the chord-by-chord path reads the joints' trig alone
    joint_trig(m, local, q);
    // d ell''/d(phi, theta) per chord against central differences
    for (int i = 1; i <= m.n; ++i) {
      const int a = m.phi(i), b = m.theta(i);
      std::array<Vector2, 3> grad;
      chord_acceleration_gradients(m.sub[i], local.trig[i], qd[a], qd[b], qdd[a], qdd[b], grad);
      for (int x = 0; x < 2; ++x) {
        const double h = 1e-6;
        std::array<std::array<ChordMotion, 3>, 2> side;
        for (int s = 0; s < 2; ++s) {
          const double phi = q[a] + (x == 0 ? (s ? h : -h) : 0.0), theta = q[b] + (x == 1 ? (s ? h : -h) : 0.0);
          const JointTrig t{std::cos(phi), std::sin(phi), std::cos(theta), std::sin(theta)};
          chord_motion(m.sub[i], t, qd[a], qd[b], qdd[a], qdd[b], side[s]);
        }
        for (int j = 0; j < 3; ++j)
          EXPECT_NEAR(grad[j][x], (side[1][j].accel - side[0][j].accel) / (2 * h), 1e-6 * (1.0 + std::abs(grad[j][x])));
      }
    }
    MatrixX delta(3, 2), rate(3, 2), accel(3, 2), lengths(3, 2);
    cable_motion(m, local, qd, qdd, delta, rate, accel);
    cable_displacements_from_trig(m, local, lengths);
    const VectorX jqd = J * qd;
    EXPECT_TRUE(near(delta, displacements(m, d, q), 1e-14));
    EXPECT_TRUE(near(lengths, delta, 1e-15));
    const std::vector<int> wanted{0b010, 0b101};
    MatrixX some(3, 2);
    cable_displacements_from_trig(m, local, some, &wanted);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) EXPECT_EQ(some(j, k), (wanted[k] >> j & 1) ? lengths(j, k) : 0.0);
    EXPECT_TRUE(near(Eigen::Map<const VectorX>(rate.data(), 6), jqd, 1e-12));
    EXPECT_TRUE(near(Eigen::Map<const VectorX>(accel.data(), 6), expected, 1e-11));
    // the taut cables' motion from the evaluated subsegments: the same entries, zeros elsewhere
    const std::vector<int> taut{trial % 2 ? 0b011 : 0b101, trial % 3 ? 0b110 : 0b001};
    for (const bool with_derivatives : {false, true}) {
      TailData e(m);
      forward_position(m, e, q, with_derivatives);
      MatrixX td(3, 2), tr(3, 2), ta(3, 2);
      taut_cable_motion(m, e, taut, qd, qdd, td, tr, ta);
      for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 3; ++j) {
          const bool on = taut[k] >> j & 1;
          EXPECT_NEAR(td(j, k), on ? delta(j, k) : 0.0, 1e-14);
          EXPECT_NEAR(tr(j, k), on ? rate(j, k) : 0.0, 1e-12);
          EXPECT_NEAR(ta(j, k), on ? accel(j, k) : 0.0, 1e-11);
        }
    }
  }
}

TEST(Dynamics, JacobianMatchesFiniteDifferencesOfTheResidual) {
  Parameters p;
  p.c1 = 7.0;  // stop damping in play
  const TailModel m{p};
  DaeModel dae(m);
  std::mt19937 rng(41);
  const int n = dae.size(), nq = m.nq;
  CableTargets targets;
  targets.delta = MatrixX::Random(3, 2) * 0.01;
  targets.rate = MatrixX::Random(3, 2) * 0.1;
  targets.accel = MatrixX::Random(3, 2);
  for (const std::vector<int>& taut : {std::vector<int>{0b110, 0b011}, std::vector<int>{0b001, 0b000},
                                       std::vector<int>{0b101, 0b010}}) {
    for (int trial = 0; trial < 3; ++trial) {
      VectorX y(n), yp(n);
      y << random_q(rng, nq, 0.8), random_q(rng, nq, 3.0), random_q(rng, 6, 5.0);
      yp << random_q(rng, nq, 3.0), random_q(rng, nq, 30.0), random_q(rng, 6, 1.0);
      const std::string what = "taut " + std::to_string(taut[0]) + "," + std::to_string(taut[1]);
      expect_jacobian_matches_differences(dae, targets, taut, y, yp, 123.0, what);
      // re-formed for another cj at the same state: the matrix jacobian() gives there
      expect_reformed_jacobian_is_direct(dae, taut, y, yp, 4.5e3, what);
    }
  }
}

TEST(Dynamics, PassiveRunConservesEnergyWithoutDamping) {
  Parameters p;
  p.c_dmp.assign(6, 0.0);
  p.c1 = 0.0;
  p.k0 = 0.0;
  const TailModel m{p};
  SimulationOptions o;
  o.rtol = 1e-9;
  o.atol = 1e-11;
  Simulator sim(m, o);
  VectorX q0 = VectorX::Constant(m.nq, 0.2), v0 = VectorX::Zero(m.nq);
  const VectorX t = VectorX::LinSpaced(11, 0.0, 0.5);
  const SimulationResult r = sim.simulate_passive(q0, v0, t);
  TailData d(m);
  const double e0 = total_energy(m, d, q0, v0);
  double drift = 0.0;
  for (int i = 0; i < t.size(); ++i)
    drift = std::max(drift, std::abs(total_energy(m, d, r.q.row(i).transpose(), r.v.row(i).transpose()) - e0));
  EXPECT_LT(drift, 1e-6 * std::abs(e0));
  EXPECT_GT((r.q.row(10) - r.q.row(0)).norm(), 0.01);  // it moved
}

namespace {
// the reference sweep (docs/model.md section 7): theta_i = 15 deg cos(pi t / 0.5 s), at the
// 501 times t of 0.5 s
Trajectory reference_sweep(const TailModel& m, const VectorX& t) {
  MatrixX q_des = MatrixX::Zero(t.size(), m.nq);
  for (Eigen::Index s = 0; s < t.size(); ++s)
    for (int i = 1; i <= m.n; ++i) q_des(s, m.theta(i)) = 15.0 * M_PI / 180.0 * std::cos(M_PI * t[s] / 0.5);
  return Trajectory::joint_angles(t, q_des);
}
}  // namespace

// The reference sweep's switches are the solution's, not the integrator's: at rtol 1e-6 and
// 1e-10 the same sets change in the same order, at the same times. A take-up whose impact
// left a released cable stretching (segment 1's at 0.213 s, releasing segment 2's cable 2)
// was answered by a take-up of that cable, whose impact unloaded segment 1, and so on: 17
// switches at rtol 1e-6 to 1e-9, 80 at 1e-10, converging to one instant.
TEST(Dynamics, SweepSwitchesConvergeWithTheTolerance) {
  const TailModel m{Parameters()};
  const VectorX t = VectorX::LinSpaced(501, 0.0, 0.5);
  const Trajectory sweep = reference_sweep(m, t);
  auto events = [&](double rtol) {
    SimulationOptions o;
    o.rtol = rtol;
    o.atol = 1e-2 * rtol;
    Simulator sim(m, o);
    return sim.simulate(sweep, t).events;
  };
  const std::vector<SwitchEvent> coarse = events(1e-6), fine = events(1e-10);
  ASSERT_EQ(coarse.size(), fine.size());
  for (std::size_t e = 0; e < coarse.size(); ++e) {
    EXPECT_EQ(coarse[e].segment, fine[e].segment) << "switch " << e;
    EXPECT_EQ(coarse[e].from, fine[e].from) << "switch " << e;
    EXPECT_EQ(coarse[e].to, fine[e].to) << "switch " << e;
    EXPECT_NEAR(coarse[e].t, fine[e].t, 1e-6) << "switch " << e;
  }
  EXPECT_GE(coarse.size(), 10u);  // segment 2's 12 -> 23 -> 13 and segment 1's own
}

// A switch changes the velocities (the impact) and the tensions, never the angles: across
// each of the sweep's switches q moves as its rates allow between the two outputs around
// it. The switch's block solves are remembered within one switch (simulator.hpp); one
// remembered from an earlier switch would put the tail back where that one was.
TEST(Dynamics, SwitchesKeepTheAnglesTheyFind) {
  const TailModel m{Parameters()};
  const int samples = 501;
  const VectorX t = VectorX::LinSpaced(samples, 0.0, 0.5);
  const Trajectory sweep = reference_sweep(m, t);
  Simulator sim(m);
  const SimulationResult r = sim.simulate(sweep, t);
  ASSERT_GE(r.events.size(), 10u);
  const double dt = t[1] - t[0], v_max = r.v.cwiseAbs().maxCoeff();
  for (const SwitchEvent& e : r.events) {
    const int i = std::min(static_cast<int>(e.t / dt), samples - 2);
    const double moved = (r.q.row(i + 1) - r.q.row(i)).cwiseAbs().maxCoeff();
    EXPECT_LE(moved, 2.0 * v_max * dt) << "switch at t = " << e.t;
  }
  // and the second run of the same simulator meets the same switches
  const SimulationResult again = sim.simulate(sweep, t);
  ASSERT_EQ(again.events.size(), r.events.size());
  for (std::size_t e = 0; e < r.events.size(); ++e) EXPECT_EQ(again.events[e].t, r.events[e].t);
  EXPECT_EQ((again.q - r.q).cwiseAbs().maxCoeff(), 0.0);
}
