#include "usrt/task_kinematics.hpp"

#include "usrt/kinematics.hpp"

namespace usrt {

namespace {
// the coordinates of joints 1..last, as (q index, joint) pairs, in chain order
template <class F>
void for_chain(const TailModel& model, int last, F f) {
  for (int i = 1; i <= last; ++i) {
    f(model.phi(i), i);
    f(model.theta(i), i);
  }
}
}  // namespace

void tip_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> D) {
  require(data, stage::kinematics, "tip_jacobian");
  const Eigen::Vector3d& p = tip_position(model, data);
  for_chain(model, model.n, [&](int a, int i) { D.col(a) = joint_axis(model, data, a).cross(p - data.o[i]); });
}

void direction_jacobian(const TailModel& model, const TailData& data, int body, Eigen::Ref<MatrixX> Z) {
  require(data, stage::kinematics, "direction_jacobian");
  Z.setZero();
  const Eigen::Vector3d z = body_direction(data, body);
  for_chain(model, body, [&](int a, int) { Z.col(a) = joint_axis(model, data, a).cross(z); });
}

void add_tip_hessian(const TailModel& model, const TailData& data, const Eigen::Vector3d& w, Eigen::Ref<MatrixX> out) {
  require(data, stage::kinematics, "add_tip_hessian");
  const Eigen::Vector3d& p = tip_position(model, data);
  // w . u_a x (u_b x r_b) = (w x u_a) . (u_b x r_b): one cross product per coordinate each side
  for_chain(model, model.n, [&](int b, int j) {
    const Eigen::Vector3d v = joint_axis(model, data, b).cross(p - data.o[j]);
    for_chain(model, j, [&](int a, int) {
      if (chain_rank(model, a) > chain_rank(model, b)) return;
      const double h = w.cross(joint_axis(model, data, a)).dot(v);
      out(a, b) += h;
      if (a != b) out(b, a) += h;
    });
  });
}

void add_direction_hessian(const TailModel& model, const TailData& data, int body, const Eigen::Vector3d& w,
                           Eigen::Ref<MatrixX> out) {
  require(data, stage::kinematics, "add_direction_hessian");
  const Eigen::Vector3d z = body_direction(data, body);
  for_chain(model, body, [&](int b, int j) {
    const Eigen::Vector3d v = joint_axis(model, data, b).cross(z);
    for_chain(model, j, [&](int a, int) {
      if (chain_rank(model, a) > chain_rank(model, b)) return;
      const double h = w.cross(joint_axis(model, data, a)).dot(v);
      out(a, b) += h;
      if (a != b) out(b, a) += h;
    });
  });
}

}  // namespace usrt
