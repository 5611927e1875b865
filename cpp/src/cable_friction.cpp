#include "usrt/cable_friction.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "usrt/kinematics.hpp"
#include "usrt/subsegment.hpp"

namespace usrt {

namespace {
using Vector3 = Eigen::Vector3d;

// atan2(sin, cos) for sin >= 0, by atan (a third of atan2's cost; the residual evaluates
// one a hole)
double angle_from(double sin_psi, double cos_psi) {
  constexpr double half_pi = 1.57079632679489661923;
  if (cos_psi > 0.0) return std::atan(sin_psi / cos_psi);
  if (sin_psi > 0.0) return half_pi + std::atan(-cos_psi / sin_psi);
  return cos_psi < 0.0 ? 2.0 * half_pi : 0.0;
}

// The wrap angle at disk 0 between the lead to the motor, -e_z, and the chord c above it
double lead_angle(const Vector3& c) { return angle_from(std::sqrt(c.x() * c.x() + c.y() * c.y()), -c.z()); }

// Q_i v for Q_i = RY(phi_i) RX(theta_i), one rotation after the other (fewer products than
// the matrix's)
Vector3 rotated(const JointTrig& t, const Vector3& v) {
  const double wy = t.ct * v.y() - t.st * v.z(), wz = t.st * v.y() + t.ct * v.z();
  return {t.cp * v.x() + t.sp * wz, wy, t.cp * wz - t.sp * v.x()};
}

// The sum of angles in [0, pi] each, past 2 pi as well, as the product of their unit complex
// numbers: one arc tangent for the sum instead of one for each. A factor turns the product
// by at most half a turn, so a turn is complete when the product comes back from the lower
// half-plane to the upper.
class AngleSum {
 public:
  void add(double cos_psi, double sin_psi) {
    const bool was_lower = lower();
    const double re = re_ * cos_psi - im_ * sin_psi;
    im_ = re_ * sin_psi + im_ * cos_psi;
    re_ = re;
    if (was_lower && !lower()) ++turns_;
  }
  double angle() const {
    constexpr double pi = 3.14159265358979323846;
    return 2.0 * pi * turns_ + (lower() ? pi + angle_from(-im_, -re_) : angle_from(im_, re_));
  }

 private:
  bool lower() const { return im_ < 0.0 || (im_ == 0.0 && re_ < 0.0); }
  double re_ = 1.0, im_ = 0.0;
  int turns_ = 0;
};

// |a x c| and a . c, in scalars: Eigen's packets would load the cross product's components,
// just stored one by one, two at a time (a store-forwarding stall, costlier than the
// arithmetic); the same operations in the same order, so the same values
struct CrossAndDot {
  double cross_norm, dot;
};
CrossAndDot cross_and_dot(const Vector3& a, const Vector3& c) {
  const double x = a.y() * c.z() - a.z() * c.y(), y = a.z() * c.x() - a.x() * c.z(), z = a.x() * c.y() - a.y() * c.x();
  return {std::sqrt(x * x + y * y + z * z), a.x() * c.x() + a.y() * c.y() + a.z() * c.z()};
}

// The angle between chords a and c, and the vectors whose dot products with da and dc give
// -d psi: psi = atan2(|a^ x c^|, a^ . c^), d psi = -(na . da + nc . dc).
struct Wrap {
  double psi = 0;
  Vector3 na = Vector3::Zero(), nc = Vector3::Zero();
};
Wrap wrap_between(const Vector3& a, const Vector3& c) {
  // with S = |a x c| = |a||c| sin psi and D = a . c: na = (c - (D / |a|^2) a) / S,
  // nc = (a - (D / |c|^2) c) / S
  const CrossAndDot sd = cross_and_dot(a, c);
  const double S = sd.cross_norm, D = sd.dot;
  Wrap w;
  w.psi = angle_from(S, D);
  const double la2 = a.squaredNorm(), lc2 = c.squaredNorm();
  if (S > 1e-14 * std::sqrt(la2 * lc2)) {  // else the cone's tip: gradient 0
    w.na = (c - (D / la2) * a) / S;
    w.nc = (a - (D / lc2) * c) / S;
  }
  return w;
}

// d(chord)/d(phi_i, theta_i) of u = hole_lower - Q p: minus the rotations of p about e_y and Q e_x
struct ChordTurn {
  Vector3 d_phi, d_theta;
};
ChordTurn chord_turn(const Vector3& p, const Vector3& yaw_axis) {
  return {-Vector3::UnitY().cross(p), -yaw_axis.cross(p)};
}

void add_block(Eigen::Ref<MatrixX> out, const TailModel& model, int i, int l, const Matrix2& B) {
  const int a = model.phi(i), b = model.theta(i), c = model.phi(l), d = model.theta(l);
  out(a, c) -= B(0, 0);
  out(a, d) -= B(0, 1);
  out(b, c) -= B(1, 0);
  out(b, d) -= B(1, 1);
}
}  // namespace

void cable_rates(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                 Eigen::Ref<MatrixX> rate) {
  require(data, stage::position, "cable_rates");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i)
        s += data.sub[i].chords.dell[j].dot(Vector2(qd[model.phi(i)], qd[model.theta(i)]));
      rate(j, k) = s;
    }
}

namespace {
// psi_{i,j} for the disks from `lowest` up to top[j] - 1, without gradients: a disk's three
// sines and cosines before their angles, so that the chords' arithmetic overlaps
void wrap_angles(const TailModel& model, TailData& data, int lowest, const std::array<int, 3>& top) {
  CableFrictionState& f = data.friction;
  const int reach = std::max({top[0], top[1], top[2]});
  std::array<Vector3, 3> below;  // the chord below disk i, frame i-1 (for disk 1 the base frame)
  for (int j = 0; j < kCablesPerSegment; ++j)
    below[j] = model.sub[1].hole_lower[j] - data.sub[1].chords.hole_rotated[j];
  if (lowest == 0)  // disk 0: the lead to the motor along -e_z, the chord above
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (top[j] > 0) f.psi[0][j] = lead_angle(below[j]);
  for (int i = 1; i < reach; ++i) {
    const JointTrig& t = data.trig[i];
    const SubsegmentGeometry& g = model.sub[i + 1];
    const ChordState& above = data.sub[i + 1].chords;
    std::array<double, 3> S{}, D{};
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (i >= top[j]) continue;
      const Vector3 b = g.hole_lower[j] - above.hole_rotated[j];  // frame i
      const Vector3 c = rotated(t, b);                            // frame i-1
      const CrossAndDot sd = cross_and_dot(below[j], c);          // scale-free
      S[j] = sd.cross_norm;
      D[j] = sd.dot;
      below[j] = b;
    }
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (i < top[j]) f.psi[i][j] = angle_from(S[j], D[j]);
  }
}

// psi_{i,j} for every disk below the last tie-off, with their gradients
void wrap_angles_with_gradients(const TailModel& model, TailData& data, bool with_motor) {
  CableFrictionState& f = data.friction;
  const int last = model.seg_end.back();
  Eigen::Matrix3d Q_above = joint_rotation(data.trig[1]), Q;
  // chord i+1 in frame i and its turn with joint i+1 are chord i and its turn at the next disk
  std::array<Vector3, 3> chord_below;
  std::array<ChordTurn, 3> turn_below;
  for (int i = 0; i < last; ++i) {
    // frame i-1 (for disk 0 the base frame): the chord below disk i, towards the motor,
    // and the one above it; at disk 0 the lead to the motor
    const SubsegmentGeometry& above_g = model.sub[i + 1];
    const ChordState& above = data.sub[i + 1].chords;
    if (i > 0) {
      Q = Q_above;
      Q_above = joint_rotation(data.trig[i + 1]);
    }
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const Vector3 b = above_g.hole_lower[j] - above.hole_rotated[j];  // frame i
      const Vector3 a = i == 0 ? Vector3(-Vector3::UnitZ()) : chord_below[j];
      chord_below[j] = b;
      // b turns with joint i+1; a and c = Q b with joint i, about e_y and Q e_x
      const ChordTurn tb = chord_turn(above.hole_rotated[j], Q_above.col(0));
      if (i == 0 && !with_motor) {
        turn_below[j] = tb;
        continue;
      }
      const Vector3 c = i == 0 ? b : Vector3(Q * b);
      const Wrap w = wrap_between(a, c);
      f.psi[i][j] = w.psi;
      if (i == 0) {
        f.dpsi_below[0][j].setZero();
        f.dpsi_above[0][j] << -w.nc.dot(tb.d_phi), -w.nc.dot(tb.d_theta);
        turn_below[j] = tb;
        continue;
      }
      const Vector3 yaw = Q.col(0);
      const ChordTurn& ta = turn_below[j];
      const Vector3 dc_phi = Vector3::UnitY().cross(c), dc_theta = yaw.cross(c);
      const Vector3 nb = Q.transpose() * w.nc;
      f.dpsi_below[i][j] << -(w.na.dot(ta.d_phi) + w.nc.dot(dc_phi)), -(w.na.dot(ta.d_theta) + w.nc.dot(dc_theta));
      f.dpsi_above[i][j] << -nb.dot(tb.d_phi), -nb.dot(tb.d_theta);
      turn_below[j] = tb;
    }
  }
}

// [friction] from the chords of data.sub (forward_position's)
void friction_from_chords(const TailModel& model, TailData& data, const Eigen::Ref<const MatrixX>& rate,
                          bool with_gradients, bool with_motor, const Eigen::Ref<const MatrixX>* tensions) {
  CableFrictionState& f = data.friction;
  const Parameters& p = model.params;
  const int lowest = with_motor ? 0 : 1;  // the lowest disk, and gain column, filled
  // the cables whose gains are wanted, and for each hole the disk below which its wrap
  // angles are: every cable, or (with tensions, without gradients) those that pull
  std::array<int, 3> top{};
  for (int k = 0; k < model.n_segments; ++k) {
    int mask = 0;
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (tensions == nullptr || with_gradients || (*tensions)(j, k) != 0.0) {
        mask |= 1 << j;
        top[j] = model.seg_end[k];
      }
    f.cables[k] = mask;
  }
  if (with_gradients) wrap_angles_with_gradients(model, data, with_motor);
  else wrap_angles(model, data, lowest, top);
  f.gradients = with_gradients;
  f.motor = with_motor;

  // the sliding directions are kept while the rates stay (statics: the commanded rates hold
  // through a solve); rates written into f.rate itself are new
  const bool same_rates = rate.data() != f.rate.data() && rate == f.rate;
  if (!same_rates) f.rate = rate;
  for (int j = 0; j < kCablesPerSegment; ++j)
    for (int k = 0; k < model.n_segments; ++k) {
      if (!same_rates) {
        const double th = std::tanh(rate(j, k) / p.v_eps);
        f.sliding(j, k) = -th;
        f.dsliding(j, k) = -(1.0 - th * th) / p.v_eps;
      }
      if (!(f.cables[k] >> j & 1)) continue;
      const int r = kCablesPerSegment * k + j, end = model.seg_end[k];
      const double exponent = f.sliding(j, k) * p.mu_cable;
      // cable j of the segment below runs through the same holes up to its tie-off: with the
      // same exponent (both sliding at full speed, the common case) its gains there, times
      // this cable's at that tie-off, are this cable's; a still cable (exponent 0) has gain 1
      const int below = k > 0 && (f.cables[k - 1] >> j & 1) && f.sliding(j, k - 1) == f.sliding(j, k)
                            ? model.seg_end[k - 1]
                            : lowest;
      double wrap = 0.0, gain = 1.0;
      f.wrap(r, end) = 0.0;
      f.gain(r, end) = 1.0;
      for (int i = end - 1; i >= below; --i) {
        wrap += f.psi[i][j];
        if (exponent != 0.0) gain *= std::exp(exponent * f.psi[i][j]);
        f.wrap(r, i) = wrap;
        f.gain(r, i) = gain;
      }
      for (int i = below - 1, rb = r - kCablesPerSegment; i >= lowest; --i) {
        f.wrap(r, i) = wrap + f.wrap(rb, i);
        f.gain(r, i) = gain * f.gain(rb, i);
      }
    }
  data.valid |= stage::friction;
}

// cable (j, k) has gains in the last [friction]
bool has_gains(const CableFrictionState& f, int j, int k) { return f.cables[k] >> j & 1; }

// with tensions T: the gains of every cable that pulls
void check_gains(const TailModel& model, const CableFrictionState& f, const Eigen::Ref<const MatrixX>& T,
                 const char* who) {
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (T(j, k) != 0.0 && !has_gains(f, j, k))
        throw std::logic_error(std::string(who) + ": cable " + std::to_string(j + 1) + " of segment " +
                               std::to_string(k + 1) + " pulls, but forward_cable_friction ran with it slack");
}
}  // namespace

void forward_cable_friction(const TailModel& model, TailData& data, const Eigen::Ref<const MatrixX>& rate,
                            bool with_gradients, bool with_motor, const Eigen::Ref<const MatrixX>* tensions) {
  require(data, stage::position, "forward_cable_friction");
  friction_from_chords(model, data, rate, with_gradients, with_motor, tensions);
}

void forward_motor_gains(const TailModel& model, TailData& data) {
  require(data, stage::position | stage::friction, "forward_motor_gains");
  CableFrictionState& f = data.friction;
  if (f.motor) return;
  int holes = 0;  // those a cable with gains runs through
  for (int k = 0; k < model.n_segments; ++k) holes |= f.cables[k];
  const SubsegmentGeometry& g = model.sub[1];
  const ChordState& ch = data.sub[1].chords;
  for (int j = 0; j < kCablesPerSegment; ++j) {
    if (!(holes >> j & 1)) continue;
    f.psi[0][j] = lead_angle(g.hole_lower[j] - ch.hole_rotated[j]);
  }
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (!has_gains(f, j, k)) continue;
      const int r = kCablesPerSegment * k + j;
      const double exponent = f.sliding(j, k) * model.params.mu_cable;
      f.wrap(r, 0) = f.wrap(r, 1) + f.psi[0][j];
      f.gain(r, 0) = exponent != 0.0 ? f.gain(r, 1) * std::exp(exponent * f.psi[0][j]) : f.gain(r, 1);
    }
  f.motor = true;
}

void motor_tensions_from_trig(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                              const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out, MatrixX* delta) {
  require(data, stage::angles, "motor_tensions_from_trig");
  const Parameters& p = model.params;
  out = T;  // a slack cable's motor holds its T, 0
  if (delta != nullptr) delta->setZero();
  // from the motor up, for the cables that pull: the chords (unit) through each hole, their
  // rates and the wrap angles' sum, each motor's gain exp(s mu Psi_0) at its cable's tie-off;
  // the three holes side by side, their arithmetic overlapping. The chords are
  // cable_displacements_from_trig's (chord_lengths'): with delta, every cable's lengths summed
  // from them as it sums them.
  std::array<int, 3> top{};
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      if (T(j, k) != 0.0) top[j] = model.seg_end[k];
  std::array<AngleSum, 3> wrap;
  std::array<Vector3, 3> below;  // the chord below disk i-1, frame i-2: at disk 0 the lead to the motor
  below.fill(-Vector3::UnitZ());
  std::array<double, 3> rate{};
  const int reach = delta != nullptr ? model.n : std::max({top[0], top[1], top[2]});
  for (int i = 1, k = 0; i <= reach; ++i) {
    const JointTrig& t = data.trig[i];
    const SubsegmentGeometry& g = model.sub[i];
    const Eigen::Matrix3d Q = joint_rotation(t);
    const Vector3 yaw = Q.col(0);
    const double phi_rate = qd[model.phi(i)], theta_rate = qd[model.theta(i)];
    std::array<double, 3> ell;
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const Vector3 hp = Q * g.hole_upper[j];  // disk i's hole, frame i-1
      const Vector3 u = g.hole_lower[j] - hp;  // chord i, frame i-1
      ell[j] = u.norm();
      if (i > top[j]) continue;
      const double inverse_length = 1.0 / ell[j];
      const Vector2 dell = chord_gradient<double>(hp, u, yaw);
      rate[j] += (dell[0] * phi_rate + dell[1] * theta_rate) * inverse_length;
      const Vector3 chord = u * inverse_length, c = i == 1 ? chord : rotated(data.trig[i - 1], chord);
      const CrossAndDot sd = cross_and_dot(below[j], c);
      wrap[j].add(sd.dot, sd.cross_norm);
      below[j] = chord;
    }
    if (delta != nullptr)
      for (int s = 0; s < model.n_segments; ++s)
        if (model.seg_end[s] >= i)
          for (int j = 0; j < kCablesPerSegment; ++j) (*delta)(j, s) += ell[j] - p.l_h2h0;
    for (; k < model.n_segments && model.seg_end[k] == i; ++k)
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (T(j, k) != 0.0)
          out(j, k) = T(j, k) * std::exp(-std::tanh(rate[j] / p.v_eps) * p.mu_cable * wrap[j].angle());
  }
}

void motor_tensions_at(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out) {
  joint_trig(model, data, q);
  motor_tensions_from_trig(model, data, qd, T, out);
}

void add_friction_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                               Eigen::Ref<VectorX> out) {
  require(data, stage::position | stage::friction, "add_friction_cable_forces");
  check_gains(model, data.friction, T, "add_friction_cable_forces");
  const MatrixX& gain = data.friction.gain;
  for (int i = 1; i <= model.n; ++i) {
    Vector2 f = Vector2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j)
        if (T(j, k) != 0.0) f -= T(j, k) * gain(kCablesPerSegment * k + j, i) * data.sub[i].chords.dell[j];
    }
    out[model.phi(i)] += f[0];
    out[model.theta(i)] += f[1];
  }
}

void add_friction_cable_stiffness(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                                  Eigen::Ref<MatrixX> out) {
  require(data, stage::position | stage::derivatives | stage::friction, "add_friction_cable_stiffness");
  const CableFrictionState& f = data.friction;
  if (!f.gradients) throw std::logic_error("add_friction_cable_stiffness: needs forward_cable_friction with gradients");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (T(j, k) == 0.0) continue;
      const int r = kCablesPerSegment * k + j, end = model.seg_end[k];
      const double exponent = f.sliding(j, k) * model.params.mu_cable;
      for (int i = 1; i <= end; ++i) {
        const double tension = T(j, k) * f.gain(r, i);
        const ChordState& ch = data.sub[i].chords;
        add_block(out, model, i, i, tension * ch.hell[j]);
        // d Psi_i / d(phi_l, theta_l), Psi_i = sum_{m=i}^{end-1} psi_m: psi_l's own joint, and
        // psi_{l-1}'s joint above its disk
        for (int l = i; l <= end; ++l) {
          Vector2 g = Vector2::Zero();
          if (l < end) g += f.dpsi_below[l][j];
          if (l > i) g += f.dpsi_above[l - 1][j];
          add_block(out, model, i, l, (tension * exponent) * ch.dell[j] * g.transpose());
        }
      }
    }
}

void add_friction_rate_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                                   Eigen::Ref<MatrixX> dq, Eigen::Ref<MatrixX> dv) {
  require(data, stage::position | stage::derivatives | stage::velocity | stage::friction,
          "add_friction_rate_derivatives");
  const CableFrictionState& f = data.friction;
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      if (T(j, k) == 0.0) continue;
      const int r = kCablesPerSegment * k + j, end = model.seg_end[k];
      for (int i = 1; i <= end; ++i) {
        // d(chord tension)/d rate, then rate = sum_l d ell_l . v_l
        const double d_rate = T(j, k) * f.gain(r, i) * model.params.mu_cable * f.wrap(r, i) * f.dsliding(j, k);
        if (d_rate == 0.0) continue;
        const Vector2 g = d_rate * data.sub[i].chords.dell[j];
        for (int l = 1; l <= end; ++l) {
          const ChordState& cl = data.sub[l].chords;
          const Vector2 vl(data.qd[model.phi(l)], data.qd[model.theta(l)]);
          add_block(dq, model, i, l, g * (cl.hell[j] * vl).transpose());
          add_block(dv, model, i, l, g * cl.dell[j].transpose());
        }
      }
    }
}

void friction_cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> Jf) {
  require(data, stage::position | stage::friction, "friction_cable_jacobian");
  for (int k = 0; k < model.n_segments; ++k)
    if (data.friction.cables[k] != (1 << kCablesPerSegment) - 1)
      throw std::logic_error("friction_cable_jacobian: needs forward_cable_friction with every cable's gains");
  Jf.setZero();
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * k + j;
      for (int i = 1; i <= model.seg_end[k]; ++i) {
        const Vector2 g = data.friction.gain(r, i) * data.sub[i].chords.dell[j];
        Jf(r, model.phi(i)) = g[0];
        Jf(r, model.theta(i)) = g[1];
      }
    }
}

void motor_tensions(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                    Eigen::Ref<MatrixX> out) {
  require(data, stage::friction, "motor_tensions");
  if (!data.friction.motor) throw std::logic_error("motor_tensions: needs forward_cable_friction with the motor's gains");
  check_gains(model, data.friction, T, "motor_tensions");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j)
      out(j, k) = T(j, k) == 0.0 ? T(j, k) : T(j, k) * data.friction.gain(kCablesPerSegment * k + j, 0);
}

void chord_tensions(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                    Eigen::Ref<MatrixX> out) {
  require(data, stage::friction, "chord_tensions");
  check_gains(model, data.friction, T, "chord_tensions");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * k + j;
      for (int i = 1; i <= model.n; ++i)
        out(r, i - 1) = i > model.seg_end[k] ? std::numeric_limits<double>::quiet_NaN()
                        : T(j, k) == 0.0     ? T(j, k)
                                             : T(j, k) * data.friction.gain(r, i);
    }
}

}  // namespace usrt
