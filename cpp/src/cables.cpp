#include "usrt/cables.hpp"

#include "usrt/cable_acceleration.hpp"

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

void cable_motion(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                  const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta, Eigen::Ref<MatrixX> rate,
                  Eigen::Ref<MatrixX> accel) {
  const double l0 = model.params.l_h2h0;
  delta.setZero();
  rate.setZero();
  accel.setZero();
  std::array<ChordMotion, 3> c;
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    chord_motion(model.sub[i], data.trig[i], qd[a], qd[b], qdd[a], qdd[b], c);
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j) {
        delta(j, k) += c[j].ell - l0;
        rate(j, k) += c[j].rate;
        accel(j, k) += c[j].accel;
      }
    }
  }
}

void taut_cable_motion(const TailModel& model, const TailData& data, const std::vector<int>& taut,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta,
                       Eigen::Ref<MatrixX> rate, Eigen::Ref<MatrixX> accel) {
  const double l0 = model.params.l_h2h0;
  delta.setZero();
  rate.setZero();
  accel.setZero();
  std::array<ChordMotion, 3> c;
  for (int i = 1; i <= model.n; ++i) {
    int mask = 0;  // the chords of subsegment i that a taut cable runs through
    for (int k = 0; k < model.n_segments; ++k)
      if (model.seg_end[k] >= i) mask |= taut[k];
    if (mask == 0) continue;
    const int a = model.phi(i), b = model.theta(i);
    chord_motion_at(model.sub[i], data.sub[i], data.trig[i], mask, qd[a], qd[b], qdd[a], qdd[b], c);
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (taut[k] >> j & 1) {
          delta(j, k) += c[j].ell - l0;
          rate(j, k) += c[j].rate;
          accel(j, k) += c[j].accel;
        }
    }
  }
}

void cable_displacements_from_trig(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta,
                                   const std::vector<int>* wanted) {
  const double l0 = model.params.l_h2h0;
  delta.setZero();
  std::array<double, 3> ell{};
  for (int i = 1; i <= model.n; ++i) {
    int mask = 0;  // the chords of subsegment i that a wanted cable runs through
    for (int k = 0; k < model.n_segments; ++k)
      if (model.seg_end[k] >= i) mask |= wanted ? (*wanted)[k] : 0b111;
    if (mask == 0) continue;
    chord_lengths(model.sub[i], data.trig[i], mask, ell);
    for (int k = 0; k < model.n_segments; ++k)
      if (model.seg_end[k] >= i)
        for (int j = 0; j < kCablesPerSegment; ++j)
          if (!wanted || ((*wanted)[k] >> j & 1)) delta(j, k) += ell[j] - l0;
  }
}

}  // namespace usrt
