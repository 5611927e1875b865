#include "usrt/base_motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace usrt {

namespace {
using Eigen::Vector3d;
using Vector4 = Eigen::Vector4d;  // w, x, y, z

constexpr double kUnitTolerance = 1e-6;
const double kMaxTurnCos = std::cos(0.25 * 3.14159265358979323846);  // 90 degrees of rotation

// vec(conj(u) (x) p): the vector part of u* p, u and p as w, x, y, z
Vector3d conjugate_product_vector(const Vector4& u, const Vector4& p) {
  const Vector3d uv = u.tail<3>(), pv = p.tail<3>();
  return u[0] * pv - p[0] * uv - uv.cross(pv);
}

std::string sample(Eigen::Index i) { return "orientation[" + std::to_string(i) + "]"; }
}  // namespace

BaseState base_state(const TailModel& model, const BasePose& pose) {
  BaseState b;
  b.gravity = pose.orientation.conjugate() * (-model.params.g * Vector3d::UnitX());
  b.angular_velocity = pose.angular_velocity;
  b.angular_acceleration = pose.angular_acceleration;
  b.acceleration = pose.acceleration;
  return b;
}

Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitX())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Vector3d::UnitY())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(roll, Vector3d::UnitZ()));
}

Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q) {
  // R = Rx(yaw) Ry(pitch) Rz(roll): its first row is (cp cr, -cp sr, sp), its last column
  // (sp, -sy cp, cy cp)
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  const double pitch = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  if (std::abs(R(0, 2)) > 1.0 - 1e-12)  // gimbal lock: yaw and roll turn about the same axis
    return {std::atan2(R(1, 0), R(1, 1)), pitch, 0.0};
  return {std::atan2(-R(0, 1), R(0, 0)), pitch, std::atan2(-R(1, 2), R(2, 2))};
}

MatrixX BaseMotion::quaternions_from_rpy(const Eigen::Ref<const MatrixX>& rpy) {
  if (rpy.cols() != 3) throw std::invalid_argument("rpy: expected shape (samples, 3)");
  MatrixX out(rpy.rows(), 4);
  for (Eigen::Index i = 0; i < rpy.rows(); ++i) {
    if (!rpy.row(i).allFinite()) throw std::invalid_argument("rpy[" + std::to_string(i) + "] is not finite");
    const Eigen::Quaterniond q = quaternion_from_rpy(rpy(i, 0), rpy(i, 1), rpy(i, 2));
    Vector4 v(q.w(), q.x(), q.y(), q.z());
    if (i > 0 && v.dot(out.row(i - 1).transpose()) < 0.0) v = -v;  // the same rotation, on the previous one's side
    out.row(i) = v.transpose();
  }
  return out;
}

BaseMotion::BaseMotion(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& position,
                       const Eigen::Ref<const MatrixX>& orientation) {
  const Eigen::Index n = t.size();
  if (position.rows() != n || position.cols() != 3)
    throw std::invalid_argument("position: expected shape (" + std::to_string(n) + ", 3)");
  if (orientation.rows() != n || orientation.cols() != 4)
    throw std::invalid_argument("orientation: expected shape (" + std::to_string(n) + ", 4), w x y z");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!position.row(i).allFinite()) throw std::invalid_argument("position[" + std::to_string(i) + "] is not finite");
    if (!orientation.row(i).allFinite()) throw std::invalid_argument(sample(i) + " is not finite");
    const double norm = orientation.row(i).norm();
    if (std::abs(norm - 1.0) > kUnitTolerance)
      throw std::invalid_argument(sample(i) + ": |q| = " + std::to_string(norm) +
                                  ", not a unit quaternion (w, x, y, z)");
    if (i == 0) continue;
    const double c = orientation.row(i).dot(orientation.row(i - 1)) / (norm * orientation.row(i - 1).norm());
    if (c < 0.0)
      throw std::invalid_argument(sample(i) + " flips sign from the sample before (q and -q are the same rotation): "
                                  "give a sign-continuous stream");
    if (c < kMaxTurnCos)
      throw std::invalid_argument(sample(i) + " turns " + std::to_string(2.0 * std::acos(c) * 180.0 / 3.14159265358979323846) +
                                  " deg from the sample before: at most 90 deg between samples");
  }
  position_ = QuinticSpline(t, position);  // checks t
  orientation_ = QuinticSpline(t, orientation);
  t_begin_ = position_.t_begin();
  t_end_ = position_.t_end();
  // still: one orientation throughout and the positions on a line (uniform motion), which
  // the spline reproduces exactly, with no acceleration anywhere
  VectorX v(3), d1(3), d2(3);
  still_ = true;
  for (Eigen::Index i = 0; i < n && still_; ++i) {
    position_.evaluate(t[i], v, d1, d2);
    still_ = d2.lpNorm<Eigen::Infinity>() <= 1e-9 && orientation.row(i) == orientation.row(0);
  }
  sampled_ = true;
}

BaseMotion BaseMotion::still(const Eigen::Quaterniond& orientation, const Eigen::Vector3d& position) {
  if (!orientation.coeffs().allFinite() || std::abs(orientation.norm() - 1.0) > kUnitTolerance)
    throw std::invalid_argument("orientation: not a unit quaternion (w, x, y, z)");
  if (!position.allFinite()) throw std::invalid_argument("position: not finite");
  BaseMotion b;
  b.fixed_.orientation = orientation.normalized();
  b.fixed_.position = position;
  return b;
}

BasePose BaseMotion::pose(double t) const {
  if (!sampled_) return fixed_;
  BasePose p;
  Eigen::Matrix<double, 4, 1> s, ds, dds;
  orientation_.evaluate(t, s, ds, dds);
  const double norm = s.norm();
  const Vector4 u = s / norm;
  const Vector4 du = (ds - u * u.dot(ds)) / norm;
  const Vector4 ddu = (dds - u * u.dot(dds) - 2.0 * du * u.dot(ds) - u * du.dot(ds)) / norm;
  p.orientation = Eigen::Quaterniond(u[0], u[1], u[2], u[3]);
  p.angular_velocity = 2.0 * conjugate_product_vector(u, du);
  p.angular_acceleration = 2.0 * conjugate_product_vector(u, ddu);
  Vector3d x, dx, ddx;
  position_.evaluate(t, x, dx, ddx);
  p.position = x;
  p.velocity = dx;
  p.acceleration = p.orientation.conjugate() * ddx;
  return p;
}

}  // namespace usrt
