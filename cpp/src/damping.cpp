#include "usrt/damping.hpp"

#include "usrt/joint_stop.hpp"

namespace usrt {

namespace {
// c_i = c_dmp,i + c_lim(beta_i)
double coefficient(const TailModel& model, const TailData& data, int i) {
  return model.params.c_dmp[i - 1] + stop_damping(model.sub[i], data.sub[i].beta);
}
}  // namespace

void add_damping_forces(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position | stage::velocity, "add_damping_forces");
  for (int i = 1; i <= model.n; ++i) {
    const double c = coefficient(model, data, i);
    const double cphi = data.trig[i].cp;
    out[model.phi(i)] -= c * data.qd[model.phi(i)];
    out[model.theta(i)] -= c * cphi * cphi * data.qd[model.theta(i)];
  }
}

void add_damping_derivatives(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> d_dq,
                             Eigen::Ref<MatrixX> d_dqd) {
  require(data, stage::position | stage::velocity, "add_damping_derivatives");
  const VectorX& v = data.qd;
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    const double c = coefficient(model, data, i);
    const double cph = data.trig[i].cp, sph = data.trig[i].sp;
    d_dqd(a, a) -= c;
    d_dqd(b, b) -= c * cph * cph;
    d_dq(b, a) += 2.0 * c * cph * sph * v[b];
    // the stop's coefficient rises with beta
    const Vector2 dc = stop_damping_gradient(model.sub[i], data.sub[i].beta, data.trig[i]);
    if (dc.isZero(0.0)) continue;
    for (int x = 0; x < 2; ++x) {
      const int col = x == 0 ? a : b;
      d_dq(a, col) -= dc[x] * v[a];
      d_dq(b, col) -= dc[x] * cph * cph * v[b];
    }
  }
}

}  // namespace usrt
