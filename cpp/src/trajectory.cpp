#include "usrt/trajectory.hpp"

#include <stdexcept>

#include "usrt/cables.hpp"

namespace usrt {

Trajectory Trajectory::joint_angles(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& q) {
  Trajectory tr;
  tr.kind_ = Kind::joint_angles;
  tr.spline_ = CubicSpline(t, q);
  return tr;
}

Trajectory Trajectory::cable_displacements(const Eigen::Ref<const VectorX>& t, const Eigen::Ref<const MatrixX>& delta) {
  Trajectory tr;
  tr.kind_ = Kind::cable_displacements;
  tr.spline_ = CubicSpline(t, delta);
  return tr;
}

VectorX Trajectory::joint_angles_at(double t) const {
  if (kind_ != Kind::joint_angles) throw std::logic_error("joint_angles_at: a cable-displacement trajectory");
  VectorX v(channels()), d1(channels()), d2(channels());
  spline_.evaluate(t, v, d1, d2);
  return v;
}

void Trajectory::cable_targets(const TailModel& model, TailData& data, double t, MatrixX& delta, MatrixX& ddelta,
                               MatrixX& dddelta) const {
  const int S = model.n_segments, nc = kCablesPerSegment * S;
  delta.resize(kCablesPerSegment, S);
  ddelta.resize(kCablesPerSegment, S);
  dddelta.resize(kCablesPerSegment, S);
  VectorX v(channels()), d1(channels()), d2(channels());
  spline_.evaluate(t, v, d1, d2);
  if (kind_ == Kind::cable_displacements) {
    delta = Eigen::Map<const MatrixX>(v.data(), kCablesPerSegment, S);
    ddelta = Eigen::Map<const MatrixX>(d1.data(), kCablesPerSegment, S);
    dddelta = Eigen::Map<const MatrixX>(d2.data(), kCablesPerSegment, S);
    return;
  }
  // kinematic model: delta = delta(q), delta' = J q', delta'' = J q'' + J' q'
  forward_kinematics(model, data, v);
  evaluate_subsegments(model, data, true);
  usrt::cable_displacements(model, data, delta);
  MatrixX J(nc, model.nq);
  cable_jacobian(model, data, J);
  VectorX jdqd(nc);
  cable_jdot_qdot(model, data, d1, jdqd);
  const VectorX rate = J * d1, acc = J * d2 + jdqd;
  ddelta = Eigen::Map<const MatrixX>(rate.data(), kCablesPerSegment, S);
  dddelta = Eigen::Map<const MatrixX>(acc.data(), kCablesPerSegment, S);
}

}  // namespace usrt
