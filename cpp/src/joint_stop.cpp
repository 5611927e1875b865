#include "usrt/joint_stop.hpp"

namespace usrt {

void add_joint_stop_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_joint_stop_forces");
  add_local_forces(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.stop; }, out);
}

void add_joint_stop_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_joint_stop_stiffness");
  add_local_stiffness(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.stop; }, out);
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
