#include "usrt/cables.hpp"

namespace usrt {

void cable_displacements(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta) {
  const double l0 = model.params.l_h2h0;
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i) s += data.sub[i].ell[j] - l0;
      delta(j, k) = s;
    }
}

void cable_jacobian_row(const TailModel& model, const TailData& data, int j, int k, Eigen::Ref<VectorX> row) {
  row.setZero();
  for (int i = 1; i <= model.seg_end[k]; ++i) {
    row[model.phi(i)] = data.sub[i].dell[j][0];
    row[model.theta(i)] = data.sub[i].dell[j][1];
  }
}

void cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> J) {
  J.setZero();
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      for (int i = 1; i <= model.seg_end[k]; ++i) {
        J(3 * k + j, model.phi(i)) = data.sub[i].dell[j][0];
        J(3 * k + j, model.theta(i)) = data.sub[i].dell[j][1];
      }
}

void cable_jdot_qdot(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                     Eigen::Ref<VectorX> out) {
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i) {
        const Vector2 v(qd[model.phi(i)], qd[model.theta(i)]);
        s += v.dot(data.sub[i].hell[j] * v);
      }
      out[3 * k + j] = s;
    }
}

void add_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                      Eigen::Ref<VectorX> out) {
  for (int i = 1; i <= model.n; ++i) {
    Vector2 f = Vector2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j) f -= T(j, k) * data.sub[i].dell[j];
    }
    out[model.phi(i)] += f[0];
    out[model.theta(i)] += f[1];
  }
}

}  // namespace usrt
