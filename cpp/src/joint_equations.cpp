#include "usrt/joint_equations.hpp"

#include "usrt/cables.hpp"
#include "usrt/inertia.hpp"
#include "usrt/loads.hpp"

namespace usrt {

void joint_equations(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                     const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd,
                     const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out) {
  forward_kinematics(model, data, q);
  compute_composites(model, data);
  evaluate_subsegments(model, data, false);
  out.setZero();
  add_gravity_forces(model, data, out);
  add_spring_forces(model, data, out);
  add_damping_forces(model, data, q, qd, out);
  add_cable_forces(model, data, T, out);
  add_inertia_forces(model, data, qd, qdd, out);
}

void static_forces(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                   const Eigen::Ref<const MatrixX>& T, Eigen::Ref<VectorX> out, MatrixX* dforces_dq) {
  forward_kinematics(model, data, q);
  compute_composites(model, data);
  evaluate_subsegments(model, data, dforces_dq != nullptr);
  out.setZero();
  add_gravity_forces(model, data, out);
  add_spring_forces(model, data, out);
  add_cable_forces(model, data, T, out);
  if (dforces_dq == nullptr) return;
  MatrixX& K = *dforces_dq;
  K.setZero();
  add_gravity_stiffness(model, data, K);
  add_spring_stiffness(model, data, K);
  // d(-J^T T)/dq: each chord's Hessian block, weighted by the tensions of the cables through it
  for (int i = 1; i <= model.n; ++i) {
    Matrix2 H = Matrix2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j) H += T(j, k) * data.sub[i].hell[j];
    }
    const int a = model.phi(i), b = model.theta(i);
    K(a, a) -= H(0, 0);
    K(a, b) -= H(0, 1);
    K(b, a) -= H(1, 0);
    K(b, b) -= H(1, 1);
  }
}

double total_energy(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                    const Eigen::Ref<const VectorX>& qd) {
  forward_kinematics(model, data, q);
  evaluate_subsegments(model, data, false);
  return kinetic_energy(model, data, qd) + potential_energy(model, data);
}

}  // namespace usrt
