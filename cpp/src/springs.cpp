#include "usrt/springs.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "usrt/loads.hpp"
#include "usrt/model.hpp"

namespace usrt {

std::vector<double> zero_actuation_stiffness(const Parameters& params) {
  const TailModel model(params);
  TailData data(model);
  const VectorX q = VectorX::Zero(model.nq);
  forward_kinematics(model, data, q);
  compute_composites(model, data);
  VectorX gravity = VectorX::Zero(model.nq);
  add_gravity_forces(model, data, gravity);

  std::vector<double> k(model.n);
  for (int i = 1; i <= model.n; ++i) {
    // straight tail: spring force (k (L - L0) + F0) along s, pitch lever -e_y . (b x s/L)
    const SubsegmentGeometry& g = model.sub[i];
    const Eigen::Vector3d s = g.anchor_lower - g.anchor_upper;
    const double L = s.norm();
    const double lever = -g.anchor_upper.cross(s / L).y();  // dL/dphi at q = 0
    if (std::abs(lever) < 1e-12 || std::abs(L - params.l_spg0) < 1e-12)
      throw std::invalid_argument("zero_actuation: extension spring of joint " + std::to_string(i) +
                                  " has no pitch lever or no extension at q = 0 (check p1, p2, l_spg0)");
    // rows: gravity - (k (L - L0) + F0) lever = 0
    k[i - 1] = (gravity[model.phi(i)] / lever - params.f_spg0) / (L - params.l_spg0);
  }
  return k;
}

}  // namespace usrt
