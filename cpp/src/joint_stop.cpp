#include "usrt/joint_stop.hpp"

namespace usrt {

void add_joint_stop_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_joint_stop_forces");
  for (int i = 1; i <= model.n; ++i) {
    out[model.phi(i)] += data.sub[i].stop.force[0];
    out[model.theta(i)] += data.sub[i].stop.force[1];
  }
}

void add_joint_stop_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_joint_stop_stiffness");
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    const Matrix2& K = data.sub[i].stop.stiffness;
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
}

double joint_stop_potential(const TailModel& model, const TailData& data) {
  require(data, stage::position, "joint_stop_potential");
  double V = 0.0;
  for (int i = 1; i <= model.n; ++i) {
    const double over = data.sub[i].beta - model.sub[i].beta_lim;
    if (over > 0.0) V += 0.5 * model.sub[i].k0 * over * over;
  }
  return V;
}

}  // namespace usrt
