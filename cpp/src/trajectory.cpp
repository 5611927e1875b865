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

namespace {
void sample(const CubicSpline& spline, double t, CableTargets& out, int segments) {
  out.value.resize(spline.channels());
  out.d1.resize(spline.channels());
  out.d2.resize(spline.channels());
  out.delta.resize(kCablesPerSegment, segments);
  out.rate.resize(kCablesPerSegment, segments);
  out.accel.resize(kCablesPerSegment, segments);
  spline.evaluate(t, out.value, out.d1, out.d2, &out.interval);
}
}  // namespace

void Trajectory::cable_targets(const TailModel& model, TailData& data, double t, CableTargets& out) const {
  sample(spline_, t, out, model.n_segments);
  if (kind_ == Kind::cable_displacements) {
    out.delta = Eigen::Map<const MatrixX>(out.value.data(), kCablesPerSegment, model.n_segments);
    out.rate = Eigen::Map<const MatrixX>(out.d1.data(), kCablesPerSegment, model.n_segments);
    out.accel = Eigen::Map<const MatrixX>(out.d2.data(), kCablesPerSegment, model.n_segments);
    return;
  }
  // kinematic model: delta = delta(q), delta' = J q', delta'' = J q'' + J' q', chord by chord
  joint_trig(model, data, out.value);
  cable_motion(model, data, out.d1, out.d2, out.delta, out.rate, out.accel);
}

void Trajectory::displacement_targets(const TailModel& model, TailData& data, double t, CableTargets& out) const {
  sample(spline_, t, out, model.n_segments);
  if (kind_ == Kind::cable_displacements) {
    out.delta = Eigen::Map<const MatrixX>(out.value.data(), kCablesPerSegment, model.n_segments);
    return;
  }
  joint_trig(model, data, out.value);
  cable_displacements_from_trig(model, data, out.delta);
}

}  // namespace usrt
