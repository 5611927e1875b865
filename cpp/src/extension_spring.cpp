#include "usrt/extension_spring.hpp"

namespace usrt {

void add_extension_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_extension_spring_forces");
  add_local_forces(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.extension; }, out);
}

void add_extension_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_extension_spring_stiffness");
  add_local_stiffness(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.extension; }, out);
}

double extension_spring_potential(const TailModel& model, const TailData& data) {
  require(data, stage::position, "extension_spring_potential");
  double V = 0.0;
  for (int i = 1; i <= model.n; ++i) {
    const SubsegmentGeometry& g = model.sub[i];
    const double L = data.sub[i].extension.length;
    V += 0.5 * g.k_ex * (L - g.l_spg0) * (L - g.l_spg0) + g.f_spg0 * L;
  }
  return V;
}

}  // namespace usrt
