#include "usrt/gravity.hpp"

#include "usrt/kinematics.hpp"

namespace usrt {

namespace {
// sum_{j >= i} m_j (c_j - o_i): the subtree's first moment about joint i
Eigen::Vector3d moment_about_joint(const TailData& data, int i) {
  return data.subtree_first[i] - data.subtree_mass[i] * data.o[i];
}
}  // namespace

void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::kinematics, "add_gravity_forces");
  const Eigen::Vector3d g = gravity_vector(model);
  for (int i = 1; i <= model.n; ++i) {
    // rho . (G x g) = g . (rho x G)
    const Eigen::Vector3d G = moment_about_joint(data, i);
    out[model.phi(i)] += g.dot(data.rho[i].cross(G));
    out[model.theta(i)] += g.dot(data.gam[i].cross(G));
  }
}

void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::kinematics, "add_gravity_stiffness");
  // V = -g . sum m c; d^2 c / dq_f dq_s = u_f x (u_s x (c - o_s)) for f not after s along the chain.
  const Eigen::Vector3d g = gravity_vector(model);
  for (int s = 0; s < model.nq; ++s) {
    const int js = joint_of(model, s);
    const Eigen::Vector3d w = joint_axis(model, data, s).cross(moment_about_joint(data, js));
    for (int f = 0; f < model.nq; ++f) {
      if (chain_rank(model, f) > chain_rank(model, s)) continue;
      const double h = -g.dot(joint_axis(model, data, f).cross(w));
      out(f, s) -= h;
      if (f != s) out(s, f) -= h;
    }
  }
}

double gravity_potential(const TailModel& model, const TailData& data) {
  require(data, stage::kinematics, "gravity_potential");
  return -gravity_vector(model).dot(data.subtree_first[1]);
}

}  // namespace usrt
