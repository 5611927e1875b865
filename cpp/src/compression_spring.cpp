#include "usrt/compression_spring.hpp"

namespace usrt {

void add_compression_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_compression_spring_forces");
  for (int i = 1; i <= model.n; ++i) {
    out[model.phi(i)] += data.sub[i].compression.force[0];
    out[model.theta(i)] += data.sub[i].compression.force[1];
  }
}

void add_compression_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_compression_spring_stiffness");
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    const Matrix2& K = data.sub[i].compression.stiffness;
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
}

double compression_spring_potential(const TailModel& model, const TailData& data) {
  require(data, stage::position, "compression_spring_potential");
  double V = 0.0;
  for (int i = 1; i <= model.n; ++i) V += 0.5 * model.sub[i].k_cp * data.sub[i].beta * data.sub[i].beta;
  return V;
}

}  // namespace usrt
