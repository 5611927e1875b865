#include "usrt/forward.hpp"

#include "usrt/cable_friction.hpp"
#include "usrt/cables.hpp"
#include "usrt/compression_spring.hpp"
#include "usrt/damping.hpp"
#include "usrt/extension_spring.hpp"
#include "usrt/gravity.hpp"
#include "usrt/inertia.hpp"
#include "usrt/joint_stop.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

namespace {
// everything internal to subsegment i at the joint's trig values, for the scalar S
template <class S>
[[gnu::noinline]] void subsegment_pass(const SubsegmentGeometry& g, const S& cp, const S& sp, const S& ct, const S& st,
                     SubsegmentState& USRT_RESTRICT out) {
  const JointFrame<S> frame = joint_frame(cp, sp, ct, st);
  evaluate_cable_chords(g, frame, out.chords);
  evaluate_extension_spring(g, frame, out.extension);
  const JointBend<S> bend = joint_bend(cp, sp, ct, st);
  out.beta = value_of(bend.beta);
  evaluate_compression_spring(g, bend, out.compression);
  evaluate_joint_stop(g, bend, out.stop);
}
}  // namespace

void forward_position(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                      bool with_derivatives) {
  forward_kinematics(model, data, q);
  for (int i = 1; i <= model.n; ++i) {
    const JointTrig& t = data.trig[i];
    if (with_derivatives) {
      const TrigAD2 a(t);
      subsegment_pass(model.sub[i], a.cp, a.sp, a.ct, a.st, data.sub[i]);
    } else {
      subsegment_pass(model.sub[i], t.cp, t.sp, t.ct, t.st, data.sub[i]);
    }
  }
  data.valid |= stage::position | (with_derivatives ? stage::derivatives : 0u);
}

void forward_velocity(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qd) {
  require(data, stage::kinematics, "forward_velocity");
  data.qd = qd;
  inertia_velocity_pass(model, data);
  data.valid = (data.valid & ~stage::acceleration) | stage::velocity;
}

void forward_acceleration(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& qdd) {
  require(data, stage::kinematics | stage::velocity, "forward_acceleration");
  data.qdd = qdd;
  inertia_acceleration_pass(model, data);
  data.valid |= stage::acceleration;
}

void add_spring_and_stop_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_spring_and_stop_forces");
  for (int i = 1; i <= model.n; ++i) {
    const SubsegmentState& s = data.sub[i];
    const Vector2 f = s.extension.force + s.compression.force + s.stop.force;
    out[model.phi(i)] += f[0];
    out[model.theta(i)] += f[1];
  }
}

void add_spring_and_stop_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_spring_and_stop_stiffness");
  for (int i = 1; i <= model.n; ++i) {
    const SubsegmentState& s = data.sub[i];
    const Matrix2 K = s.extension.stiffness + s.compression.stiffness + s.stop.stiffness;
    const int a = model.phi(i), b = model.theta(i);
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
}

void joint_equations(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                     const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd,
                     const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out) {
  forward_position(model, data, q);
  forward_velocity(model, data, qd);
  forward_acceleration(model, data, qdd);
  out.setZero();
  add_gravity_forces(model, data, out);
  add_spring_and_stop_forces(model, data, out);
  add_damping_forces(model, data, out);
  if (has_cable_friction(model)) {
    cable_rates(model, data, qd, data.friction.rate);
    forward_cable_friction(model, data, data.friction.rate, false, false, &T);
    add_friction_cable_forces(model, data, T, out);
  } else {
    add_cable_forces(model, data, T, out);
  }
  add_inertia_forces(model, data, out);
}

void static_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                   const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out, MatrixX* dforces_dq,
                   const MatrixX* cable_rate) {
  forward_position(model, data, q, dforces_dq != nullptr);
  out.setZero();
  add_gravity_forces(model, data, out);
  add_spring_and_stop_forces(model, data, out);
  const bool friction = has_cable_friction(model);
  if (friction) {
    if (cable_rate == nullptr) data.friction.rate.setZero();
    // the commanded rates themselves, not a copy: forward_cable_friction keeps the sliding
    // directions while they stay
    forward_cable_friction(model, data, cable_rate != nullptr ? *cable_rate : data.friction.rate,
                           dforces_dq != nullptr, false, &T);
    add_friction_cable_forces(model, data, T, out);
  } else {
    add_cable_forces(model, data, T, out);
  }
  if (dforces_dq == nullptr) return;
  MatrixX& K = *dforces_dq;
  K.setZero();
  add_gravity_stiffness(model, data, K);
  add_spring_and_stop_stiffness(model, data, K);
  if (friction) add_friction_cable_stiffness(model, data, T, K);
  else add_cable_stiffness(model, data, T, K);
}

double potential_energy(const TailModel& model, const TailData& data) {
  return gravity_potential(model, data) + extension_spring_potential(model, data) +
         compression_spring_potential(model, data) + joint_stop_potential(model, data);
}

double total_energy(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                    const Eigen::Ref<const VectorX>& qd) {
  forward_position(model, data, q);
  forward_velocity(model, data, qd);
  return kinetic_energy(model, data) + potential_energy(model, data);
}

}  // namespace usrt
