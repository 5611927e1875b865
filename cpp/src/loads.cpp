#include "usrt/loads.hpp"

#include <cmath>

namespace usrt {

void compute_composites(const TailModel& model, TailData& data, bool with_inertia) {
  const Parameters& p = model.params;
  const int n = model.n;
  data.comp_mass[n + 1] = 0.0;
  data.comp_first[n + 1].setZero();
  for (int i = n; i >= 1; --i) {
    const double m = p.mass[i - 1];
    data.comp_mass[i] = data.comp_mass[i + 1] + m;
    data.comp_first[i] = data.comp_first[i + 1] + m * data.c[i];
  }
  if (!with_inertia) return;
  data.comp_second[n + 1].setZero();
  data.comp_rot[n + 1].setZero();
  for (int i = n; i >= 1; --i) {
    const Eigen::Vector3d& c = data.c[i];
    data.comp_second[i].noalias() = data.comp_second[i + 1] + p.mass[i - 1] * c * c.transpose();
    data.comp_rot[i].noalias() = data.comp_rot[i + 1] + data.R[i] * model.inertia_body[i] * data.R[i].transpose();
  }
}

namespace {
// sum_{j >= i} m_j (c_j - o_i): the subtree's first moment about joint i
Eigen::Vector3d moment_about_joint(const TailData& data, int i) {
  return data.comp_first[i] - data.comp_mass[i] * data.o[i];
}
// e_x . (a x b)
double ex_cross(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.y() * b.z() - a.z() * b.y(); }
}  // namespace

void add_gravity_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  const double g = model.params.g;
  for (int i = 1; i <= model.n; ++i) {
    const Eigen::Vector3d G = moment_about_joint(data, i);
    // rho . (G x (-g e_x)) = -g e_x . (rho x G)
    out[model.phi(i)] -= g * ex_cross(data.rho[i], G);
    out[model.theta(i)] -= g * ex_cross(data.gam[i], G);
  }
}

void add_gravity_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  // V = g e_x . sum m c; d^2 c / dq_f dq_s = u_f x (u_s x (c - o_s)) for f not after s along the chain.
  const double g = model.params.g;
  for (int s = 0; s < model.nq; ++s) {
    const int js = joint_of(model, s);
    const Eigen::Vector3d w = joint_axis(model, data, s).cross(moment_about_joint(data, js));
    for (int f = 0; f < model.nq; ++f) {
      if (chain_rank(model, f) > chain_rank(model, s)) continue;
      const double h = g * ex_cross(joint_axis(model, data, f), w);
      out(f, s) -= h;
      if (f != s) out(s, f) -= h;
    }
  }
}

void add_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  for (int i = 1; i <= model.n; ++i) {
    out[model.phi(i)] += data.sub[i].force[0];
    out[model.theta(i)] += data.sub[i].force[1];
  }
}

void add_damping_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& q,
                        const Eigen::Ref<const VectorX>& qd, Eigen::Ref<VectorX> out) {
  const Parameters& p = model.params;
  for (int i = 1; i <= model.n; ++i) {
    // damping acts on the roll-free relative angular velocity (theta' cos phi, phi', 0)
    const double beta = data.sub[i].beta;
    const double c = p.c_dmp[i - 1] + (beta > p.beta_lim ? p.c1 * (beta - p.beta_lim) : 0.0);
    const double cphi = std::cos(q[model.phi(i)]);
    out[model.phi(i)] -= c * qd[model.phi(i)];
    out[model.theta(i)] -= c * cphi * cphi * qd[model.theta(i)];
  }
}

void add_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    const Matrix2& K = data.sub[i].stiffness;
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
}

double potential_energy(const TailModel& model, const TailData& data) {
  const Parameters& p = model.params;
  double V = 0.0;
  for (int i = 1; i <= model.n; ++i) {
    V += p.mass[i - 1] * p.g * data.c[i].x();
    const double L = (spring_anchor_lower(model, data, i) - spring_anchor_upper(model, data, i)).norm();
    V += 0.5 * p.k_ex[i - 1] * (L - p.l_spg0) * (L - p.l_spg0) + p.f_spg0 * L;
    const double beta = data.sub[i].beta;
    V += 0.5 * p.k_cp[i - 1] * beta * beta;
    if (beta > p.beta_lim) V += 0.5 * p.k0 * (beta - p.beta_lim) * (beta - p.beta_lim);
  }
  return V;
}

}  // namespace usrt
