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
  const int S = model.n_segments;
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
  // kinematic model: delta = delta(q), delta' = J q', delta'' = J q'' + J' q', chord by chord
  joint_trig(model, data, v);
  cable_motion(model, data, d1, d2, delta, ddelta, dddelta);
}

}  // namespace usrt
