// A prescribed motion for the dynamic model: samples of the desired joint angles
// q_des(t) (mapped through the kinematic model, docs/model.md section 5) or of the cable
// displacements delta_des(t), interpolated by a C2 cubic spline.
#pragma once

#include "usrt/kinematics.hpp"
#include "usrt/spline.hpp"

namespace usrt {

// delta_des and its first two time derivatives, each 3 x n_segments, and the spline's
// channels at the same time (kept so that evaluating targets allocates nothing)
struct CableTargets {
  MatrixX delta, rate, accel;
  VectorX value, d1, d2;  // q_des or delta_des, and their first two derivatives
  Eigen::Index interval = 0;  // the spline's interval at the last time, where the next search starts
};

class Trajectory {
 public:
  enum class Kind { joint_angles, cable_displacements };

  // t (samples), q (samples x nq)
  static Trajectory joint_angles(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& q);
  // t (samples), delta (samples x 3 n_segments, row layout [segment][cable])
  static Trajectory cable_displacements(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& delta);

  Kind kind() const { return kind_; }
  double t_begin() const { return spline_.t_begin(); }
  double t_end() const { return spline_.t_end(); }
  Eigen::Index channels() const { return spline_.channels(); }
  // the samples it was made from: times, and q or delta rows as given
  const VectorX& sample_times() const { return spline_.knots(); }
  const MatrixX& samples() const { return spline_.samples(); }

  // delta_des, its first and second time derivatives at t. data is scratch for the
  // kinematic map.
  void cable_targets(const TailModel& model, TailData& data, double t, CableTargets& out) const;
  // delta_des at t alone (out.rate and out.accel are left as they were), for root functions
  void displacement_targets(const TailModel& model, TailData& data, double t, CableTargets& out) const;

  // q_des(t) (joint-angle trajectories only)
  VectorX joint_angles_at(double t) const;
  // the interpolant's channels and their first two derivatives at t
  void evaluate(double t, Eigen::Ref<VectorX> value, Eigen::Ref<VectorX> d1, Eigen::Ref<VectorX> d2) const {
    spline_.evaluate(t, value, d1, d2);
  }

 private:
  Kind kind_ = Kind::cable_displacements;
  CubicSpline spline_;
};

}  // namespace usrt
