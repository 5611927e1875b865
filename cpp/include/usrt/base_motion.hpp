// A prescribed motion of the base (docs/model.md section 8): the pose of the base frame in the
// world (the base frame at rest: x up, gravity -g e_x), its origin o_1 at p_b and its axes
// R_b (world <- base, a unit quaternion w, x, y, z), sampled over time and interpolated C4,
// so that the accelerations the links feel are C2 (a C2 interpolant's are piecewise linear:
// their kinks at every sample cut the integrator's steps short, a 1 kHz trot's by a third):
//   position: the quintic spline of each coordinate (quintic_spline.hpp), A = R_b^T p_b'';
//   orientation: the same spline through the sign-continuous quaternion samples, projected
//     back onto the unit sphere, q(t) = s(t) / |s(t)|. It passes through every sample, is C4
//     because s is and |s| stays near 1 (consecutive samples at most 90 degrees apart), and
//     its rates follow in closed form from q' and q'' of the projection:
//     (0, Omega) = 2 q* q',  (0, Omega') = 2 q* q''  (base axes; q* q' has no scalar part
//     for a unit q, and the derivative of q'* q' is real).
// Roll, pitch and yaw are the robot's, in this frame whose vertical is x: yaw about x (up),
// pitch about y (lateral), roll about z (the tail axis, the robot's longitudinal one),
// applied yaw first: R_b = Rx(yaw) Ry(pitch) Rz(roll), the ZYX convention of a z-up vehicle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>

#include "usrt/model.hpp"
#include "usrt/quintic_spline.hpp"

namespace usrt {

// The base's pose and motion at one time: world-frame position and velocity of o_1, the
// orientation, and the rates in base axes.
struct BasePose {
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();     // world <- base, unit
  Eigen::Vector3d position = Eigen::Vector3d::Zero();                  // m, world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();                  // m/s, world
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();              // m/s^2, base axes: A = R_b^T p_b''
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();          // rad/s, base axes: Omega
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();      // rad/s^2, base axes: Omega'
};

// The links' view of a pose (TailData::base): g_b = R_b^T (-g e_x) and the rates.
BaseState base_state(const TailModel& model, const BasePose& pose);

// The unit quaternion of roll, pitch, yaw (rad; see above).
Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw);
// Its inverse: (roll, pitch, yaw) with pitch in [-90, 90] degrees, roll and yaw in
// (-180, 180]; at pitch +-90 degrees (gimbal lock) yaw is 0 and roll holds the whole turn.
Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q);

class BaseMotion {
 public:
  // t (samples >= 2, finite, increasing), position (samples x 3, m), orientation (samples x 4,
  // w x y z: unit to 1e-6, each within 90 degrees of the last and on its side, q . q_prev > 0).
  // Throws std::invalid_argument naming the sample.
  BaseMotion(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& position,
             const Eigen::Ref<const MatrixX>& orientation);
  // Roll, pitch, yaw samples (samples x 3, rad) as sign-continuous quaternions.
  static MatrixX quaternions_from_rpy(const Eigen::Ref<const MatrixX>& rpy);
  // A base held still at one pose, at any time.
  static BaseMotion still(const Eigen::Quaterniond& orientation, const Eigen::Vector3d& position = Eigen::Vector3d::Zero());

  BasePose pose(double t) const;  // within [t_begin, t_end]
  BaseState state(const TailModel& model, double t) const { return base_state(model, pose(t)); }

  // no angular motion and no acceleration anywhere (a still base, or one moving uniformly)
  bool is_still() const { return still_; }
  double t_begin() const { return t_begin_; }
  double t_end() const { return t_end_; }

 private:
  BaseMotion() = default;
  bool sampled_ = false;  // splines, else the one pose fixed_
  bool still_ = true;
  BasePose fixed_;  // the pose of a still base
  double t_begin_ = -std::numeric_limits<double>::infinity(), t_end_ = std::numeric_limits<double>::infinity();
  QuinticSpline position_, orientation_;
};

}  // namespace usrt
