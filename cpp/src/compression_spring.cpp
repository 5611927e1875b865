#include "usrt/compression_spring.hpp"

namespace usrt {

void add_compression_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_compression_spring_forces");
  add_local_forces(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.compression; }, out);
}

void add_compression_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_compression_spring_stiffness");
  add_local_stiffness(model, data, [](const SubsegmentState& s) -> const LocalLoad& { return s.compression; }, out);
}

double compression_spring_potential(const TailModel& model, const TailData& data) {
  require(data, stage::position, "compression_spring_potential");
  double V = 0.0;
  for (int i = 1; i <= model.n; ++i) V += 0.5 * model.sub[i].k_cp * data.sub[i].beta * data.sub[i].beta;
  return V;
}

}  // namespace usrt
