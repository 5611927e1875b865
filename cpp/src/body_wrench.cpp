#include "usrt/body_wrench.hpp"

#include "usrt/gravity.hpp"

namespace usrt {

Wrench static_body_wrench(const TailModel&, const TailData& data) {
  require(data, stage::kinematics, "static_body_wrench");
  const Eigen::Vector3d& g = gravity_vector(data);
  Wrench w;
  w << data.subtree_mass[1] * g, data.subtree_first[1].cross(g);
  return w;
}

Wrench body_wrench(const TailModel& model, const TailData& data) {
  require(data, stage::acceleration, "body_wrench");
  Wrench w = static_body_wrench(model, data);
  w.head<3>() += data.inertia_force;
  w.tail<3>() += data.inertia_moment;
  return w;
}

}  // namespace usrt
