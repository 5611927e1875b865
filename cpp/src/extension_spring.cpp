#include "usrt/extension_spring.hpp"

namespace usrt {

void add_extension_spring_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_extension_spring_forces");
  for (int i = 1; i <= model.n; ++i) {
    out[model.phi(i)] += data.sub[i].extension.force[0];
    out[model.theta(i)] += data.sub[i].extension.force[1];
  }
}

void add_extension_spring_stiffness(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_extension_spring_stiffness");
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    const Matrix2& K = data.sub[i].extension.stiffness;
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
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
