#include "usrt/floating_body.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace usrt {

namespace {
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;  // w, x, y, z
using spatial::cross_force;
using spatial::Matrix6;
using spatial::Vector6;

Eigen::Quaterniond quaternion(const Eigen::Ref<const VectorX>& y, int at) {
  return Eigen::Quaterniond(y[at], y[at + 1], y[at + 2], y[at + 3]);
}
}  // namespace

void Body::validate() const {
  if (!(std::isfinite(mass) && mass > 0.0)) throw std::invalid_argument("Body.mass: must be a finite value > 0 (kg)");
  if (!inertia.allFinite()) throw std::invalid_argument("Body.inertia: not finite");
  if (!com.allFinite()) throw std::invalid_argument("Body.com: not finite");
  const double scale = inertia.cwiseAbs().maxCoeff();
  if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale)
    throw std::invalid_argument("Body.inertia: not symmetric");
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Matrix3d>(inertia, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(e[0] > 0.0)) throw std::invalid_argument("Body.inertia: not positive definite (kg m^2, about the COM)");
  if (e[0] + e[1] < e[2] * (1.0 - 1e-12))
    throw std::invalid_argument("Body.inertia: principal moments " + std::to_string(e[0]) + ", " +
                                std::to_string(e[1]) + ", " + std::to_string(e[2]) +
                                " break the triangle inequality of a rigid body");
}

FloatingBody::FloatingBody(const TailModel& model, const Body& body, int offset)
    : body_(body), g_(model.params.g), offset_(offset) {
  body_.validate();
  inertia_ = spatial::inertia(body_.mass, body_.com, body_.inertia);
}

void FloatingBody::put(const BodyState& s, Eigen::Ref<VectorX> y) const {
  const Eigen::Quaterniond q = s.orientation.normalized();
  y.segment<4>(offset_ + kOrientation) << q.w(), q.x(), q.y(), q.z();
  y.segment<3>(offset_ + kOmega) = s.angular_velocity;
  y.segment<3>(offset_ + kPosition) = s.position;
  y.segment<3>(offset_ + kVelocity) = s.velocity;
}

BodyState FloatingBody::get(const Eigen::Ref<const VectorX>& y) const {
  BodyState s;
  s.orientation = quaternion(y, offset_ + kOrientation).normalized();
  s.angular_velocity = y.segment<3>(offset_ + kOmega);
  s.position = y.segment<3>(offset_ + kPosition);
  s.velocity = y.segment<3>(offset_ + kVelocity);
  return s;
}

void FloatingBody::set_base(const VectorX& y, const VectorX& yp, BaseState& base) const {
  base.gravity.setZero();
  base.angular_velocity = y.segment<3>(offset_ + kOmega);
  base.angular_acceleration = yp.segment<3>(offset_ + kOmega);
  base.acceleration = y.segment<3>(offset_ + kAcceleration);
}

void FloatingBody::rates(const VectorX& y, Eigen::Ref<VectorX> yp) const {
  const int o = offset_;
  const Vector4d q = y.segment<4>(o + kOrientation);
  const Vector3d w = y.segment<3>(o + kOmega);
  yp.segment<4>(o + kOrientation) << -0.5 * q.tail<3>().dot(w), 0.5 * (q[0] * w + q.tail<3>().cross(w));
  yp.segment<4>(o + kOrientation) -= kNormRate * (q.squaredNorm() - 1.0) * q;
  yp.segment<3>(o + kPosition) = y.segment<3>(o + kVelocity);
  yp.segment<3>(o + kVelocity) =
      quaternion(y, o + kOrientation).normalized() * Vector3d(y.segment<3>(o + kAcceleration)) - g_ * Vector3d::UnitX();
}

void FloatingBody::residual(const TailData& data, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) const {
  require(data, stage::acceleration, "FloatingBody::residual");
  const int o = offset_;
  const Vector4d q = y.segment<4>(o + kOrientation);
  const Vector3d w = y.segment<3>(o + kOmega);
  // q (x) (0, w): (-x . w, s w + x x w)
  Vector4d qw;
  qw << -q.tail<3>().dot(w), q[0] * w + q.tail<3>().cross(w);
  F.segment<4>(o + kRowOrientation) =
      yp.segment<4>(o + kOrientation) - 0.5 * qw + kNormRate * (q.squaredNorm() - 1.0) * q;
  const Vector6 V0 = spatial::join(w, Vector3d::Zero());
  const Vector6 A0 = spatial::join(yp.segment<3>(o + kOmega), y.segment<3>(o + kAcceleration));
  const Vector6 tail = spatial::join(data.inertia_moment, data.inertia_force);
  F.segment<6>(o + kRowMotion) = tail - (inertia_ * A0 + cross_force(V0, inertia_ * V0));
  F.segment<3>(o + kRowPosition) = yp.segment<3>(o + kPosition) - y.segment<3>(o + kVelocity);
  const Vector3d a = quaternion(y, o + kOrientation).normalized() * Vector3d(y.segment<3>(o + kAcceleration));
  F.segment<3>(o + kRowVelocity) = yp.segment<3>(o + kVelocity) - a + g_ * Vector3d::UnitX();
}

}  // namespace usrt

namespace usrt {

void FloatingBody::jacobian(const TailModel& model, const BaseDerivatives& d, const VectorX& y, double cj,
                            Eigen::Ref<MatrixX> jac, Eigen::Ref<MatrixX> d_dyp) const {
  const int nq = model.nq, iv = nq, o = offset_;
  const int iw = o + kOmega, ia = o + kAcceleration;
  // the tail's joint rows in the base's motion
  for (int a = 0; a < nq; ++a)
    for (int k = 0; k < 3; ++k) {
      jac(nq + a, iw + k) += d.rows_domega(a, k) - cj * d.coupling(k, a);
      d_dyp(nq + a, iw + k) = -d.coupling(k, a);
      jac(nq + a, ia + k) -= d.coupling(3 + k, a);
    }
  // the body's Newton-Euler rows
  const Vector3d w = y.segment<3>(iw);
  const Vector6 V0 = spatial::join(w, Vector3d::Zero());
  const Vector6 IV0 = inertia_ * V0;
  const Matrix6 I_all = d.inertia + inertia_;
  const int rm = o + kRowMotion;
  for (int m = 0; m < 6; ++m) {
    for (int a = 0; a < nq; ++a) {
      jac(rm + m, a) = -d.force_dq(m, a);
      jac(rm + m, iv + a) = -d.force_dqd(m, a) - cj * d.coupling(m, a);
      d_dyp(rm + m, iv + a) = -d.coupling(m, a);
    }
  }
  for (int k = 0; k < 3; ++k) {
    const Vector6 x = Vector6::Unit(k);
    const Vector6 gyro = cross_force(x, IV0) + cross_force(V0, inertia_ * x);
    for (int m = 0; m < 6; ++m) {
      jac(rm + m, iw + k) = -d.force_domega(m, k) - gyro[m] - cj * I_all(m, k);
      d_dyp(rm + m, iw + k) = -I_all(m, k);
      jac(rm + m, ia + k) = -I_all(m, 3 + k);
    }
  }
  // the quaternion's rows: q' - 1/2 L(Omega) q + kappa (|q|^2 - 1) q, with q (x) (0, w) = L(w) q = G(q) w
  const Vector4d q = y.segment<4>(o + kOrientation);
  const Vector3d x = q.tail<3>();
  Eigen::Matrix4d L;
  L << 0.0, -w.transpose(), w, -spatial::skew(w);
  Eigen::Matrix<double, 4, 3> G;
  G << -x.transpose(), q[0] * Matrix3d::Identity() + spatial::skew(x);
  const int rq = o + kRowOrientation, iq = o + kOrientation;
  jac.block<4, 4>(rq, iq) = cj * Eigen::Matrix4d::Identity() - 0.5 * L +
                            kNormRate * ((q.squaredNorm() - 1.0) * Eigen::Matrix4d::Identity() + 2.0 * q * q.transpose());
  d_dyp.block<4, 4>(rq, iq).setIdentity();
  jac.block<4, 3>(rq, iw) = -0.5 * G;
  // position and velocity rows
  const int rp = o + kRowPosition, rv = o + kRowVelocity, ip = o + kPosition, iu = o + kVelocity;
  for (int i = 0; i < 3; ++i) {
    jac(rp + i, ip + i) = cj;
    d_dyp(rp + i, ip + i) = 1.0;
    jac(rp + i, iu + i) = -1.0;
    jac(rv + i, iu + i) = cj;
    d_dyp(rv + i, iu + i) = 1.0;
  }
  // d(R(q/|q|) a)/dq: for a unit (s, x), R a = a + 2 s x x a + 2 x x (x x a), then the
  // normalisation's (I - qhat qhat^T) / |q|
  const double norm = q.norm();
  const Vector4d qh = q / norm;
  const double s = qh[0];
  const Vector3d xh = qh.tail<3>(), acc = y.segment<3>(ia);
  Eigen::Matrix<double, 3, 4> dRa;
  dRa.col(0) = 2.0 * xh.cross(acc);
  dRa.rightCols<3>() = -2.0 * s * spatial::skew(acc) +
                       2.0 * (xh.dot(acc) * Matrix3d::Identity() + xh * acc.transpose() - 2.0 * acc * xh.transpose());
  jac.block<3, 4>(rv, iq) = -dRa * (Eigen::Matrix4d::Identity() - qh * qh.transpose()) / norm;
  jac.block<3, 3>(rv, ia) = -Eigen::Quaterniond(qh[0], qh[1], qh[2], qh[3]).toRotationMatrix();
}

void FloatingBody::mass_matrix(const MatrixX& M, const BaseDerivatives& d, MatrixX& out) const {
  const Eigen::Index nq = M.rows();
  out.resize(nq + 6, nq + 6);
  out.topLeftCorner(nq, nq) = M;
  out.bottomLeftCorner(6, nq) = d.coupling;
  out.topRightCorner(nq, 6) = d.coupling.transpose();
  out.bottomRightCorner<6, 6>() = d.inertia + inertia_;
}

spatial::Vector6 FloatingBody::bias(const TailData& data) const {
  require(data, stage::acceleration, "FloatingBody::bias");
  const Vector6 V0 = spatial::join(data.base.angular_velocity, Vector3d::Zero());
  return cross_force(V0, inertia_ * V0) - spatial::join(data.inertia_moment, data.inertia_force);
}

}  // namespace usrt
