#include "usrt/cables.hpp"

#include "usrt/cable_acceleration.hpp"

namespace usrt {

void cable_displacements(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta) {
  require(data, stage::position, "cable_displacements");
  const double l0 = model.params.l_h2h0;
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i) s += data.sub[i].chords.ell[j] - l0;
      delta(j, k) = s;
    }
}

void cable_jacobian_row(const TailModel& model, const TailData& data, int j, int k, Eigen::Ref<VectorX> row) {
  require(data, stage::position, "cable_jacobian_row");
  row.setZero();
  for (int i = 1; i <= model.seg_end[k]; ++i) {
    row[model.phi(i)] = data.sub[i].chords.dell[j][0];
    row[model.theta(i)] = data.sub[i].chords.dell[j][1];
  }
}

void cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> J) {
  require(data, stage::position, "cable_jacobian");
  J.setZero();
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      for (int i = 1; i <= model.seg_end[k]; ++i) {
        J(3 * k + j, model.phi(i)) = data.sub[i].chords.dell[j][0];
        J(3 * k + j, model.theta(i)) = data.sub[i].chords.dell[j][1];
      }
}

void cable_jdot_qdot(const TailModel& model, const TailData& data, Eigen::Ref<VectorX> out) {
  require(data, stage::position | stage::derivatives | stage::velocity, "cable_jdot_qdot");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i) {
        const Vector2 v(data.qd[model.phi(i)], data.qd[model.theta(i)]);
        s += v.dot(data.sub[i].chords.hell[j] * v);
      }
      out[3 * k + j] = s;
    }
}

namespace {
// the joint rows of tensions tension(i, j, k), chord by chord
template <class Tension>
void add_tension_forces(const TailModel& model, const TailData& data, const Tension& tension, Eigen::Ref<VectorX> out) {
  for (int i = 1; i <= model.n; ++i) {
    Vector2 f = Vector2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j) f -= tension(i, j, k) * data.sub[i].chords.dell[j];
    }
    out[model.phi(i)] += f[0];
    out[model.theta(i)] += f[1];
  }
}
}  // namespace

void add_chord_tension_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& chord_T,
                              Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_chord_tension_forces");
  add_tension_forces(model, data, [&](int i, int j, int k) { return chord_T(kCablesPerSegment * k + j, i - 1); }, out);
}

void add_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                      Eigen::Ref<VectorX> out) {
  require(data, stage::position, "add_cable_forces");
  add_tension_forces(model, data, [&](int, int j, int k) { return T(j, k); }, out);
}

void add_cable_stiffness(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                         Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives, "add_cable_stiffness");
  for (int i = 1; i <= model.n; ++i) {
    Matrix2 H = Matrix2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j) H += T(j, k) * data.sub[i].chords.hell[j];
    }
    const int a = model.phi(i), b = model.theta(i);
    out(a, a) -= H(0, 0);
    out(a, b) -= H(0, 1);
    out(b, a) -= H(1, 0);
    out(b, b) -= H(1, 1);
  }
}

int chords_through(const TailModel& model, int i, const std::vector<int>* cables) {
  int mask = 0;
  for (int k = 0; k < model.n_segments; ++k)
    if (model.seg_end[k] >= i) mask |= cables ? (*cables)[k] : 0b111;
  return mask;
}

namespace {
// subsegment i's chord motion added to the cables in `cables` (null: all) that run through it
void add_chord_motion(const TailModel& model, int i, const std::vector<int>* cables,
                      const std::array<ChordMotion, 3>& c, Eigen::Ref<MatrixX> delta, Eigen::Ref<MatrixX> rate,
                      Eigen::Ref<MatrixX> accel) {
  for (int k = 0; k < model.n_segments; ++k) {
    if (model.seg_end[k] < i) continue;
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (!cables || ((*cables)[k] >> j & 1)) {
        delta(j, k) += c[j].ell - model.params.l_h2h0;
        rate(j, k) += c[j].rate;
        accel(j, k) += c[j].accel;
      }
  }
}
}  // namespace

void cable_motion(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                  const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta, Eigen::Ref<MatrixX> rate,
                  Eigen::Ref<MatrixX> accel) {
  require(data, stage::angles, "cable_motion");
  delta.setZero();
  rate.setZero();
  accel.setZero();
  std::array<ChordMotion, 3> c;
  for (int i = 1; i <= model.n; ++i) {
    const int a = model.phi(i), b = model.theta(i);
    chord_motion(model.sub[i], data.trig[i], qd[a], qd[b], qdd[a], qdd[b], c);
    add_chord_motion(model, i, nullptr, c, delta, rate, accel);
  }
}

void taut_cable_motion(const TailModel& model, const TailData& data, const std::vector<int>& taut,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> delta,
                       Eigen::Ref<MatrixX> rate, Eigen::Ref<MatrixX> accel) {
  require(data, stage::position, "taut_cable_motion");
  delta.setZero();
  rate.setZero();
  accel.setZero();
  std::array<ChordMotion, 3> c;
  for (int i = 1; i <= model.n; ++i) {
    const int mask = chords_through(model, i, &taut);
    if (mask == 0) continue;
    const int a = model.phi(i), b = model.theta(i);
    chord_motion_at(model.sub[i], data.sub[i].chords, data.trig[i], mask, qd[a], qd[b], qdd[a], qdd[b], c);
    add_chord_motion(model, i, &taut, c, delta, rate, accel);
  }
}

void cable_displacements_from_trig(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> delta,
                                   const std::vector<int>* wanted) {
  require(data, stage::angles, "cable_displacements_from_trig");
  const double l0 = model.params.l_h2h0;
  delta.setZero();
  std::array<double, 3> ell{};
  for (int i = 1; i <= model.n; ++i) {
    const int mask = chords_through(model, i, wanted);
    if (mask == 0) continue;
    chord_lengths(model.sub[i], data.trig[i], mask, ell);
    for (int k = 0; k < model.n_segments; ++k)
      if (model.seg_end[k] >= i)
        for (int j = 0; j < kCablesPerSegment; ++j)
          if (!wanted || ((*wanted)[k] >> j & 1)) delta(j, k) += ell[j] - l0;
  }
}

}  // namespace usrt
