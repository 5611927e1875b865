#include "usrt/gravity.hpp"

#include "usrt/kinematics.hpp"

namespace usrt {

namespace {
// sum_{j >= i} m_j (c_j - o_i): the subtree's first moment about joint i
Eigen::Vector3d moment_about_joint(const TailData& data, int i) {
  return data.subtree_first[i] - data.subtree_mass[i] * data.o[i];
}
// g . (a x b), written out, with the level base's g along -e_x taken on its own (the rows
// and their Hessian form it nq^2 times; Eigen's cross and dot cost several times as much)
inline double triple(const Eigen::Vector3d& g, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (g.y() == 0.0 && g.z() == 0.0) return g.x() * (a.y() * b.z() - a.z() * b.y());
  return g.x() * (a.y() * b.z() - a.z() * b.y()) + g.y() * (a.z() * b.x() - a.x() * b.z()) +
         g.z() * (a.x() * b.y() - a.y() * b.x());
}
}  // namespace

void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::kinematics, "add_gravity_forces");
  const Eigen::Vector3d& g = gravity_vector(data);
  for (int i = 1; i <= model.n; ++i) {
    // rho . (G x g) = g . (rho x G)
    const Eigen::Vector3d G = moment_about_joint(data, i);
    out[model.phi(i)] += triple(g, data.rho[i], G);
    out[model.theta(i)] += triple(g, data.gam[i], G);
  }
}

void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::kinematics, "add_gravity_stiffness");
  // V = -g . sum m c; d^2 c / dq_f dq_s = u_f x (u_s x (c - o_s)) for f not after s along the chain.
  const Eigen::Vector3d& g = gravity_vector(data);
  for (int s = 0; s < model.nq; ++s) {
    const int js = joint_of(model, s);
    const Eigen::Vector3d w = joint_axis(model, data, s).cross(moment_about_joint(data, js));
    for (int f = 0; f < model.nq; ++f) {
      if (chain_rank(model, f) > chain_rank(model, s)) continue;
      const double h = -triple(g, joint_axis(model, data, f), w);
      out(f, s) -= h;
      if (f != s) out(s, f) -= h;
    }
  }
}

void add_gravity_stiffness_product(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& v,
                                   Eigen::Ref<VectorX> out) {
  require(data, stage::kinematics, "add_gravity_stiffness_product");
  // With w_s = u_s x G_s, the stiffness is K(f, s) = g . (u_f x w_s) for f not after s (and its
  // mirror), so (K v)_f = g . (u_f x sum_{s from f on} v_s w_s) + w_f . sum_{s before f} v_s (g x u_s):
  // a sum from the tip and one from the base along the chain (phi_1, theta_1, phi_2, ...).
  const Eigen::Vector3d g = gravity_vector(data);
  const int n = model.n;
  Eigen::Vector3d after = Eigen::Vector3d::Zero();
  for (int i = n; i >= 1; --i) {
    const Eigen::Vector3d G = moment_about_joint(data, i);
    const int a = model.phi(i), b = model.theta(i);
    after += v[b] * data.gam[i].cross(G);
    out[b] += triple(g, data.gam[i], after);
    after += v[a] * data.rho[i].cross(G);
    out[a] += triple(g, data.rho[i], after);
  }
  Eigen::Vector3d before = Eigen::Vector3d::Zero();
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector3d G = moment_about_joint(data, i);
    const int a = model.phi(i), b = model.theta(i);
    out[a] += before.dot(data.rho[i].cross(G));
    before += v[a] * g.cross(data.rho[i]);
    out[b] += before.dot(data.gam[i].cross(G));
    before += v[b] * g.cross(data.gam[i]);
  }
}

double gravity_potential(const TailModel& model, const TailData& data) {
  require(data, stage::kinematics, "gravity_potential");
  return -gravity_vector(data).dot(data.subtree_first[1]);
}

}  // namespace usrt
