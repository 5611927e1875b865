// The prescribed base motion (docs/model.md section 8): C4 through its samples, its rates the
// derivatives of its pose, roll-pitch-yaw, the samples it refuses, and a simulator that
// runs on one and then on the level base.
#include <cmath>

#include "fixture.hpp"
#include "usrt/base_motion.hpp"
#include "usrt/simulator.hpp"

using namespace usrt;
using namespace usrt::test;

namespace {

// an analytic motion: position and roll, pitch, yaw as smooth functions of time
Eigen::Vector3d position_at(double t) { return {0.02 * std::sin(9.0 * t), 0.1 * t, -0.03 * std::cos(5.0 * t)}; }
Eigen::Vector3d rpy_at(double t) { return {0.4 * std::sin(6.0 * t), 0.3 * std::cos(4.0 * t), 1.5 * t}; }

BaseMotion sampled(int samples, double t_end) {
  const VectorX t = VectorX::LinSpaced(samples, 0.0, t_end);
  MatrixX p(samples, 3), rpy(samples, 3);
  for (int i = 0; i < samples; ++i) {
    p.row(i) = position_at(t[i]).transpose();
    rpy.row(i) = rpy_at(t[i]).transpose();
  }
  return BaseMotion(t, p, BaseMotion::quaternions_from_rpy(rpy));
}

}  // namespace

TEST(BaseMotion, RollPitchYawAreTheRobotsAboutTheBaseAxes) {
  // R = Rx(yaw) Ry(pitch) Rz(roll): roll alone turns about the tail axis z, and so on
  const double a = 0.3;
  const Eigen::Matrix3d roll = quaternion_from_rpy(a, 0, 0).toRotationMatrix();
  const Eigen::Matrix3d pitch = quaternion_from_rpy(0, a, 0).toRotationMatrix();
  const Eigen::Matrix3d yaw = quaternion_from_rpy(0, 0, a).toRotationMatrix();
  EXPECT_TRUE(near(roll * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_TRUE(near(pitch * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY(), 1e-15));
  EXPECT_TRUE(near(yaw * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(), 1e-15));
  EXPECT_NEAR((roll * Eigen::Vector3d::UnitX()).y(), std::sin(a), 1e-15);  // x (up) tips towards +y
  const Eigen::Matrix3d all = quaternion_from_rpy(0.1, 0.2, 0.3).toRotationMatrix();
  EXPECT_TRUE(near(all, (quaternion_from_rpy(0, 0, 0.3) * quaternion_from_rpy(0, 0.2, 0) *
                         quaternion_from_rpy(0.1, 0, 0)).toRotationMatrix(), 1e-15));
}

TEST(BaseMotion, RollPitchYawComeBackFromTheQuaternion) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> turn(-M_PI, M_PI), tip(-0.5 * M_PI, 0.5 * M_PI);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d rpy(turn(rng), tip(rng), turn(rng));
    const Eigen::Quaterniond q = quaternion_from_rpy(rpy[0], rpy[1], rpy[2]);
    EXPECT_TRUE(near(rpy_from_quaternion(q), rpy, 1e-9)) << rpy.transpose();
    EXPECT_TRUE(near(rpy_from_quaternion(Eigen::Quaterniond(-q.coeffs())), rpy, 1e-9));  // -q: the same rotation
  }
  // gimbal lock: pitch +-90 degrees, the rotation kept with yaw 0
  for (double pitch : {0.5 * M_PI, -0.5 * M_PI}) {
    const Eigen::Quaterniond q = quaternion_from_rpy(0.4, pitch, -0.7);
    const Eigen::Vector3d back = rpy_from_quaternion(q);
    EXPECT_NEAR(back[1], pitch, 1e-6);
    EXPECT_EQ(back[2], 0.0);
    EXPECT_TRUE(near(quaternion_from_rpy(back[0], back[1], back[2]).toRotationMatrix(), q.toRotationMatrix(), 1e-6));
  }
}

TEST(BaseMotion, PassesThroughItsSamplesWithTheirRates) {
  const int samples = 401;
  const double t_end = 2.0;
  const BaseMotion b = sampled(samples, t_end);
  EXPECT_FALSE(b.is_still());
  for (int i = 0; i < samples; i += 37) {
    const double t = t_end * i / (samples - 1);
    const BasePose p = b.pose(t);
    EXPECT_TRUE(near(p.position, position_at(t), 1e-15));
    const Eigen::Vector3d r = rpy_at(t);
    EXPECT_LT(p.orientation.angularDistance(quaternion_from_rpy(r[0], r[1], r[2])), 1e-12);
  }
  // the rates are the pose's derivatives: Omega from R' = R [Omega]x, A = R^T p'', by
  // central differences of the interpolant itself
  const double h = 1e-5;
  for (double t : {0.1234, 0.777, 1.5001}) {
    const BasePose p = b.pose(t), a = b.pose(t - h), c = b.pose(t + h);
    const Eigen::Matrix3d R = p.orientation.toRotationMatrix();
    const Eigen::Matrix3d dR = (c.orientation.toRotationMatrix() - a.orientation.toRotationMatrix()) / (2 * h);
    const Eigen::Matrix3d W = R.transpose() * dR;
    EXPECT_TRUE(near(Eigen::Vector3d(W(2, 1), W(0, 2), W(1, 0)), p.angular_velocity, 1e-7));
    EXPECT_TRUE(near((c.angular_velocity - a.angular_velocity) / (2 * h), p.angular_acceleration, 1e-5));
    EXPECT_TRUE(near((c.position - a.position) / (2 * h), p.velocity, 1e-8));
    EXPECT_TRUE(near(R * p.acceleration, (c.velocity - a.velocity) / (2 * h), 1e-6));
  }
  // and they converge to the analytic motion's: omega = yaw' e_x + pitch' Rx e_y + roll' Rx Ry e_z
  // in the world, Omega = R^T omega (at 5 ms sampling, to the spline's error)
  const double t = 0.9;
  const Eigen::Vector3d r = rpy_at(t), dr = (rpy_at(t + h) - rpy_at(t - h)) / (2 * h);
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(r[2], Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(r[1], Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d omega = dr[2] * Eigen::Vector3d::UnitX() + dr[1] * Rx.col(1) + dr[0] * (Rx * Ry).col(2);
  const Eigen::Vector3d expected = quaternion_from_rpy(r[0], r[1], r[2]).conjugate() * omega;
  EXPECT_LT((b.pose(t).angular_velocity - expected).norm(), 1e-4 * expected.norm());
}

TEST(BaseMotion, ItsAccelerationsAreContinuouslyDifferentiableAtItsKnots) {
  // samples unevenly spaced; at each knot the pose, Omega, Omega' and A from both sides agree
  const int samples = 12;
  VectorX t(samples);
  for (int i = 0; i < samples; ++i) t[i] = 0.1 * i + 0.03 * std::sin(2.0 * i);
  MatrixX p(samples, 3), rpy(samples, 3);
  for (int i = 0; i < samples; ++i) {
    p.row(i) = position_at(t[i]).transpose();
    rpy.row(i) = rpy_at(t[i]).transpose();
  }
  const BaseMotion b(t, p, BaseMotion::quaternions_from_rpy(rpy));
  const double e = 1e-9;
  for (int i = 1; i < samples - 1; ++i) {
    const BasePose l = b.pose(t[i] - e), r = b.pose(t[i] + e);
    EXPECT_LT(l.orientation.angularDistance(r.orientation), 1e-7) << i;
    EXPECT_TRUE(near(l.angular_velocity, r.angular_velocity, 1e-6)) << i;
    EXPECT_TRUE(near(l.angular_acceleration, r.angular_acceleration, 1e-5)) << i;
    EXPECT_TRUE(near(l.acceleration, r.acceleration, 1e-6)) << i;
  }
  // and so is the jerk, A' and Omega'' (a C2 interpolant's jumps at every knot), by one-sided
  // second-order differences from each side
  const double h = 1e-4;
  const auto one_sided = [&](double t, double side, auto rate) {
    const BasePose p0 = b.pose(t + side * 1e-12), p1 = b.pose(t + side * h), p2 = b.pose(t + 2 * side * h);
    return Eigen::Vector3d(side * (-3.0 * rate(p0) + 4.0 * rate(p1) - rate(p2)) / (2 * h));
  };
  const auto A = [](const BasePose& p) { return Eigen::Vector3d(p.acceleration); };
  const auto alpha = [](const BasePose& p) { return Eigen::Vector3d(p.angular_acceleration); };
  for (int i = 1; i < samples - 1; ++i) {
    const Eigen::Vector3d jl = one_sided(t[i], -1, A), jr = one_sided(t[i], 1, A);
    EXPECT_LT((jl - jr).norm(), 1e-4 * (1.0 + jl.norm())) << i;
    const Eigen::Vector3d al = one_sided(t[i], -1, alpha), ar = one_sided(t[i], 1, alpha);
    EXPECT_LT((al - ar).norm(), 1e-4 * (1.0 + al.norm())) << i;
  }
}

TEST(BaseMotion, StillAndUniformBasesAreStill) {
  const BaseMotion held = BaseMotion::still(quaternion_from_rpy(0.3, -0.2, 0.1), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(held.is_still());
  const BasePose p = held.pose(123.0);
  EXPECT_EQ(p.angular_velocity.norm() + p.acceleration.norm(), 0.0);
  const TailModel m{Parameters()};
  const BaseState s = held.state(m, 0.0);
  EXPECT_TRUE(near(s.gravity, p.orientation.conjugate() * Eigen::Vector3d(-9.81, 0, 0), 1e-15));
  // a uniform translation: still, its velocity kept
  const VectorX t = VectorX::LinSpaced(5, 0.0, 1.0);
  MatrixX x(5, 3), q(5, 4);
  for (int i = 0; i < 5; ++i) {
    x.row(i) << 0.5 * t[i], 0.0, -t[i];
    q.row(i) << 1.0, 0.0, 0.0, 0.0;
  }
  const BaseMotion uniform(t, x, q);
  EXPECT_TRUE(uniform.is_still());
  EXPECT_TRUE(near(uniform.pose(0.3).velocity, Eigen::Vector3d(0.5, 0.0, -1.0), 1e-13));
  x(2, 1) = 1e-3;
  EXPECT_FALSE(BaseMotion(t, x, q).is_still());
}

TEST(BaseMotion, RefusesSamplesItCannotInterpolate) {
  const VectorX t = VectorX::LinSpaced(4, 0.0, 0.3);
  const MatrixX x = MatrixX::Zero(4, 3);
  MatrixX q(4, 4);
  q << 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0;
  EXPECT_NO_THROW(BaseMotion(t, x, q));
  auto message = [&](const MatrixX& qq, const VectorX& tt) {
    try {
      BaseMotion(tt, x, qq);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  MatrixX bad = q;
  bad(2, 0) = 1.01;
  EXPECT_NE(message(bad, t).find("orientation[2]: |q| = 1.01"), std::string::npos) << message(bad, t);
  bad = q;
  bad.row(2) *= -1.0;  // the same rotation, the other sign
  EXPECT_NE(message(bad, t).find("orientation[2] flips sign"), std::string::npos) << message(bad, t);
  bad = q;
  bad.row(3) << std::cos(0.9), std::sin(0.9), 0, 0;  // 103 degrees in one step
  EXPECT_NE(message(bad, t).find("orientation[3] turns 103.1"), std::string::npos) << message(bad, t);
  bad = q;
  bad(1, 3) = std::nan("");
  EXPECT_NE(message(bad, t).find("orientation[1] is not finite"), std::string::npos) << message(bad, t);
  VectorX back = t;
  back[2] = back[1];
  EXPECT_NE(message(q, back).find("t[2] does not increase"), std::string::npos) << message(q, back);
  // roll-pitch-yaw samples become sign-continuous quaternions however they wrap
  MatrixX rpy(3, 3);
  rpy << 3.1, 0, 0, -3.1, 0, 0, -3.0, 0, 0;
  const MatrixX qs = BaseMotion::quaternions_from_rpy(rpy);
  EXPECT_GT(qs.row(1).dot(qs.row(0)), 0.99);
  EXPECT_NO_THROW(BaseMotion(VectorX::LinSpaced(3, 0, 1), MatrixX::Zero(3, 3), qs));
}

TEST(BaseMotion, ASimulatorRunOnAMovingBaseThenOnTheLevelOneRecordsTheLevelOnesWrench) {
  // the outputs' body wrench is taken on the run's own base, not the last run's last pose
  const TailModel model{Parameters()};
  const BaseMotion moving = sampled(101, 0.2);
  Mount on_it;
  on_it.base = &moving;
  VectorX q0 = VectorX::Constant(model.nq, 0.2);
  const VectorX v0 = VectorX::Zero(model.nq), t_out = VectorX::LinSpaced(11, 0.0, 0.2);
  Simulator reused(model);
  const SimulationResult carried = reused.simulate_passive(q0, v0, t_out, on_it);
  const SimulationResult level = reused.simulate_passive(q0, v0, t_out);
  const SimulationResult fresh = Simulator(model).simulate_passive(q0, v0, t_out);
  EXPECT_GT((carried.body_wrench - fresh.body_wrench).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((level.body_wrench - fresh.body_wrench).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((level.q - fresh.q).cwiseAbs().maxCoeff(), 1e-12);
}
