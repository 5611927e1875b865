#include "usrt/inertia.hpp"

#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

void inertia_velocity_pass(const TailModel& model, TailData& data) {
  data.omega[0] = data.base.angular_velocity;  // the recursion starts from the base's motion (docs/model.md section 8)
  for (int i = 1; i <= model.n; ++i) {
    const Eigen::Vector3d w_mid = data.omega[i - 1] + data.qd[model.phi(i)] * data.rho[i];  // after the pitch axis
    data.omega[i] = w_mid + data.qd[model.theta(i)] * data.gam[i];
  }
}

void inertia_acceleration_pass(const TailModel& model, TailData& data) {
  const Parameters& p = model.params;
  const int n = model.n;
  const VectorX& qd = data.qd;
  const VectorX& qdd = data.qdd;
  // forward: angular acceleration of each body, acceleration of each joint centre
  data.alpha[0] = data.base.angular_acceleration;
  data.acc_o[1] = data.base.acceleration;
  for (int i = 1; i <= n; ++i) {
    const double dphi = qd[model.phi(i)], dtheta = qd[model.theta(i)];
    const Eigen::Vector3d& rho = data.rho[i];
    const Eigen::Vector3d& gam = data.gam[i];
    const Eigen::Vector3d w_mid = data.omega[i - 1] + dphi * rho;  // after the pitch axis
    data.alpha[i] = data.alpha[i - 1] + qdd[model.phi(i)] * rho + qdd[model.theta(i)] * gam +
                    dphi * data.omega[i - 1].cross(rho) + dtheta * w_mid.cross(gam);
    if (i > 1) {
      const Eigen::Vector3d r = data.o[i] - data.o[i - 1];
      const Eigen::Vector3d& w = data.omega[i - 1];
      data.acc_o[i] = data.acc_o[i - 1] + data.alpha[i - 1].cross(r) + w.cross(w.cross(r));
    }
  }
  // backward: d'Alembert force and moment of links i..n about o_i
  Eigen::Vector3d f_sum = Eigen::Vector3d::Zero();  // sum F_j
  Eigen::Vector3d m_sum = Eigen::Vector3d::Zero();  // sum N_j + c_j x F_j (about the origin, o_1)
  for (int i = n; i >= 1; --i) {
    const Eigen::Vector3d& w = data.omega[i];
    const Eigen::Vector3d r = data.c[i] - data.o[i];
    const Eigen::Vector3d acc_c = data.acc_o[i] + data.alpha[i].cross(r) + w.cross(w.cross(r));
    // I alpha and I w in the body frame: R diag(I) R^T x without forming the product
    const Eigen::Matrix3d& R = data.R[i];
    const Eigen::Vector3d& Ib = p.inertia[i - 1];
    const Eigen::Vector3d I_alpha = R * Ib.cwiseProduct(R.transpose() * data.alpha[i]);
    const Eigen::Vector3d I_w = R * Ib.cwiseProduct(R.transpose() * w);
    const Eigen::Vector3d F = -p.mass[i - 1] * acc_c;
    const Eigen::Vector3d N = -(I_alpha + w.cross(I_w));
    f_sum += F;
    m_sum += N + data.c[i].cross(F);
    const Eigen::Vector3d M_inr = m_sum - data.o[i].cross(f_sum);
    data.inertia[model.phi(i)] = data.rho[i].dot(M_inr);
    data.inertia[model.theta(i)] = data.gam[i].dot(M_inr);
  }
  data.inertia_force = f_sum;
  data.inertia_moment = m_sum;
}

void add_inertia_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::acceleration, "add_inertia_forces");
  for (int a = 0; a < model.nq; ++a) out[a] += data.inertia[a];
}

void mass_matrix(const TailModel& model, TailData& data, Eigen::Ref<MatrixX> M) {
  require(data, stage::kinematics, "mass_matrix");
  const int n = model.n;
  data.subtree_second[n + 1].setZero();
  data.subtree_rot[n + 1].setZero();
  for (int i = n; i >= 1; --i) {
    const Eigen::Vector3d& c = data.c[i];
    data.subtree_second[i].noalias() = data.subtree_second[i + 1] + model.params.mass[i - 1] * c * c.transpose();
    data.subtree_rot[i].noalias() = data.subtree_rot[i + 1] + data.R[i] * model.inertia_body[i] * data.R[i].transpose();
  }
  // M_ab = u_a . (K_b u_b + (o_b - o_a) x (u_b x G_b)) for a not after b along the chain, where
  // K_b is the rotational inertia of bodies joint(b)..n about o_b and G_b their first moment about o_b.
  for (int b = 0; b < model.nq; ++b) {
    const int jb = joint_of(model, b);
    const Eigen::Vector3d& ob = data.o[jb];
    const double mc = data.subtree_mass[jb];
    const Eigen::Vector3d& S = data.subtree_first[jb];
    const Eigen::Vector3d G = S - mc * ob;
    // sum m (c - o)(c - o)^T
    const Eigen::Matrix3d P =
        data.subtree_second[jb] - ob * S.transpose() - S * ob.transpose() + mc * ob * ob.transpose();
    const Eigen::Matrix3d K = data.subtree_rot[jb] + P.trace() * Eigen::Matrix3d::Identity() - P;
    const Eigen::Vector3d& ub = joint_axis(model, data, b);
    const Eigen::Vector3d w = K * ub;
    const Eigen::Vector3d v = ub.cross(G);
    for (int a = 0; a < model.nq; ++a) {
      if (chain_rank(model, a) > chain_rank(model, b)) continue;
      const Eigen::Vector3d& ua = joint_axis(model, data, a);
      const double m_ab = ua.dot(w + (ob - data.o[joint_of(model, a)]).cross(v));
      M(a, b) = m_ab;
      M(b, a) = m_ab;
    }
  }
}

void bias_forces(const TailModel& model, TailData& data, Eigen::Ref<VectorX> h) {
  forward_acceleration(model, data, VectorX::Zero(model.nq));
  h = -data.inertia;
}

double kinetic_energy(const TailModel& model, const TailData& data) {
  require(data, stage::velocity, "kinetic_energy");
  const Parameters& p = model.params;
  double K = 0.0;
  Eigen::Vector3d v_o = Eigen::Vector3d::Zero();  // velocity of joint centre i relative to the base
  for (int i = 1; i <= model.n; ++i) {
    if (i > 1) v_o += (data.omega[i - 1] - data.omega[0]).cross(data.o[i] - data.o[i - 1]);
    const Eigen::Vector3d w = data.omega[i] - data.omega[0];
    const Eigen::Vector3d v_c = v_o + w.cross(data.c[i] - data.o[i]);
    const Eigen::Vector3d w_body = data.R[i].transpose() * w;
    K += 0.5 * (p.mass[i - 1] * v_c.squaredNorm() + w_body.dot(p.inertia[i - 1].cwiseProduct(w_body)));
  }
  return K;
}

}  // namespace usrt
