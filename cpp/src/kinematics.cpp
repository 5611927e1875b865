#include "usrt/kinematics.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace usrt {

void check_configuration(const TailModel& model, const Eigen::Ref<const VectorX>& q, const char* name) {
  if (q.size() != model.nq)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(model.nq) +
                                " values (phi_1..phi_n, theta_1..theta_n), got " + std::to_string(q.size()));
  for (Eigen::Index a = 0; a < q.size(); ++a)
    if (!std::isfinite(q[a]))
      throw std::invalid_argument(std::string(name) + "[" + std::to_string(a) + "] is not finite");
}

void joint_trig(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q) {
  data.q = q;
  for (int i = 1; i <= model.n; ++i)
    data.trig[i] = {std::cos(q[model.phi(i)]), std::sin(q[model.phi(i)]), std::cos(q[model.theta(i)]),
                    std::sin(q[model.theta(i)])};
  data.valid = stage::angles;
}

void forward_kinematics(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q) {
  const Parameters& p = model.params;
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  data.R[0].setIdentity();
  data.d[0] = -p.l_d2j0 * ez;
  joint_trig(model, data, q);
  for (int i = 1; i <= model.n; ++i) {
    const Eigen::Matrix3d Q = joint_rotation(data.trig[i]);
    data.o[i] = (i == 1) ? Eigen::Vector3d::Zero() : Eigen::Vector3d(data.o[i - 1] + p.l_j2j * data.R[i - 1].col(2));
    data.rho[i] = data.R[i - 1].col(1);
    data.R[i].noalias() = data.R[i - 1] * Q;
    data.gam[i] = data.R[i].col(0);
    data.d[i] = data.o[i] + p.l_j2d * data.R[i].col(2);
    data.c[i] = data.o[i] + p.l_j2c * data.R[i].col(2);
  }
  const int n = model.n;
  data.subtree_mass[n + 1] = 0.0;
  data.subtree_first[n + 1].setZero();
  for (int i = n; i >= 1; --i) {
    const double m = p.mass[i - 1];
    data.subtree_mass[i] = data.subtree_mass[i + 1] + m;
    data.subtree_first[i] = data.subtree_first[i + 1] + m * data.c[i];
  }
  data.valid = stage::angles | stage::kinematics;
}

Eigen::Vector3d hole_position(const TailModel& model, const TailData& data, int i, int j) {
  require(data, stage::kinematics, "hole_position");
  return data.d[i] + data.R[i] * (model.params.r_hl * model.hole_dir[j]);
}

Eigen::Vector3d spring_anchor_lower(const TailModel& model, const TailData& data, int i) {
  require(data, stage::kinematics, "spring_anchor_lower");
  return data.d[i - 1] + data.R[i - 1] * model.params.p1;
}

Eigen::Vector3d spring_anchor_upper(const TailModel& model, const TailData& data, int i) {
  require(data, stage::kinematics, "spring_anchor_upper");
  return data.d[i] + data.R[i] * model.params.p2;
}

}  // namespace usrt
