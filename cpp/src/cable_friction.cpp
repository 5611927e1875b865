#include "usrt/cable_friction.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "usrt/cables.hpp"
#include "usrt/kinematics.hpp"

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

// The angle between chords a and c, and the vectors whose dot products with da and dc give
// -d psi: psi = atan2(|a^ x c^|, a^ . c^), d psi = -(na . da + nc . dc).
struct Wrap {
  double psi = 0;
  Vector3 na = Vector3::Zero(), nc = Vector3::Zero();
};
Wrap wrap_between(const Vector3& a, const Vector3& c) {
  // with S = |a x c| = |a||c| sin psi and D = a . c: na = (c - (D / |a|^2) a) / S,
  // nc = (a - (D / |c|^2) c) / S
  const double S = a.cross(c).norm(), D = a.dot(c);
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
// [friction] from the chords of data.sub (forward_position's, or motor_tensions_at's own)
void friction_from_chords(const TailModel& model, TailData& data, const Eigen::Ref<const MatrixX>& rate,
                          bool with_gradients, bool with_motor) {
  CableFrictionState& f = data.friction;
  const Parameters& p = model.params;
  const int last = model.seg_end.back();  // the wrap angles of disks 0..last-1 are needed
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
      if (i == 0 && !with_motor) {
        if (with_gradients) turn_below[j] = chord_turn(above.hole_rotated[j], Q_above.col(0));
        continue;
      }
      const Vector3 c = i == 0 ? b : Vector3(Q * b);
      if (!with_gradients) {
        f.psi[i][j] = angle_from(a.cross(c).norm(), a.dot(c));  // scale-free
        continue;
      }
      const Wrap w = wrap_between(a, c);
      f.psi[i][j] = w.psi;
      // b turns with joint i+1; a and c = Q b with joint i, about e_y and Q e_x
      const ChordTurn tb = chord_turn(above.hole_rotated[j], Q_above.col(0));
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
  f.gradients = with_gradients;
  f.motor = with_motor;
  const int lowest = with_motor ? 0 : 1;  // the lowest gain column filled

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
      const int r = kCablesPerSegment * k + j, end = model.seg_end[k];
      const double exponent = f.sliding(j, k) * p.mu_cable;
      // cable j of the segment below runs through the same holes up to its tie-off: with the
      // same exponent (both sliding at full speed, the common case) its gains there, times
      // this cable's at that tie-off, are this cable's; a still cable (exponent 0) has gain 1
      const int below = k > 0 && f.sliding(j, k - 1) == f.sliding(j, k) ? model.seg_end[k - 1] : lowest;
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
}  // namespace

void forward_cable_friction(const TailModel& model, TailData& data, const Eigen::Ref<const MatrixX>& rate,
                            bool with_gradients, bool with_motor) {
  require(data, stage::position, "forward_cable_friction");
  friction_from_chords(model, data, rate, with_gradients, with_motor);
}

void forward_motor_gains(const TailModel& model, TailData& data) {
  require(data, stage::position | stage::friction, "forward_motor_gains");
  CableFrictionState& f = data.friction;
  if (f.motor) return;
  const SubsegmentGeometry& g = model.sub[1];
  const ChordState& ch = data.sub[1].chords;
  for (int j = 0; j < kCablesPerSegment; ++j) {
    // as friction_from_chords at disk 0: the lead to the motor along -e_z, the chord above
    const Vector3 a(-Vector3::UnitZ()), c = g.hole_lower[j] - ch.hole_rotated[j];
    f.psi[0][j] = angle_from(a.cross(c).norm(), a.dot(c));
  }
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * k + j;
      const double exponent = f.sliding(j, k) * model.params.mu_cable;
      f.wrap(r, 0) = f.wrap(r, 1) + f.psi[0][j];
      f.gain(r, 0) = exponent != 0.0 ? f.gain(r, 1) * std::exp(exponent * f.psi[0][j]) : f.gain(r, 1);
    }
  f.motor = true;
}

void motor_tensions_at(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out) {
  joint_trig(model, data, q);
  for (int i = 1; i <= model.n; ++i) {
    const JointTrig& t = data.trig[i];
    evaluate_cable_chords(model.sub[i], joint_frame(t.cp, t.sp, t.ct, t.st), data.sub[i].chords);
  }
  // the chords hold; the rest of [position] does not
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double s = 0.0;
      for (int i = 1; i <= model.seg_end[k]; ++i)
        s += data.sub[i].chords.dell[j].dot(Vector2(qd[model.phi(i)], qd[model.theta(i)]));
      data.friction.rate(j, k) = s;
    }
  friction_from_chords(model, data, data.friction.rate, false, true);
  motor_tensions(model, data, T, out);
}

void add_friction_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                               Eigen::Ref<VectorX> out) {
  require(data, stage::position | stage::friction, "add_friction_cable_forces");
  const MatrixX& gain = data.friction.gain;
  for (int i = 1; i <= model.n; ++i) {
    Vector2 f = Vector2::Zero();
    for (int k = 0; k < model.n_segments; ++k) {
      if (model.seg_end[k] < i) continue;
      for (int j = 0; j < kCablesPerSegment; ++j)
        f -= T(j, k) * gain(kCablesPerSegment * k + j, i) * data.sub[i].chords.dell[j];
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
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) out(j, k) = T(j, k) * data.friction.gain(kCablesPerSegment * k + j, 0);
}

void chord_tensions(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                    Eigen::Ref<MatrixX> out) {
  require(data, stage::friction, "chord_tensions");
  for (int k = 0; k < model.n_segments; ++k)
    for (int j = 0; j < kCablesPerSegment; ++j) {
      const int r = kCablesPerSegment * k + j;
      for (int i = 1; i <= model.n; ++i)
        out(r, i - 1) = i <= model.seg_end[k] ? T(j, k) * data.friction.gain(r, i)
                                               : std::numeric_limits<double>::quiet_NaN();
    }
}

}  // namespace usrt
