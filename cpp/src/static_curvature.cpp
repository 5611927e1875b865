#include "usrt/static_curvature.hpp"

#include <cmath>

#include "usrt/compression_spring.hpp"
#include "usrt/gravity.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

namespace {

// A compression-spring force in AD3 (evaluate_compression_spring's output for that scalar).
struct ForceAD3 {
  Vec2<AD3> force;
};
inline void store_force(const Vec2<AD3>& f, ForceAD3& out) { out.force = f; }

// cos, sin of a joint's angles as AD3: value and first derivatives in (phi, theta), each with
// its own derivatives
struct TrigAD3 {
  AD3 cp, sp, ct, st;
  explicit TrigAD3(const JointTrig& t) {
    using D = Eigen::Matrix<AD2, 2, 1>;
    const AD2 zero(0.0, Vector2::Zero());
    cp = AD3(AD2(t.cp, Vector2(-t.sp, 0.0)), D(AD2(-t.sp, Vector2(-t.cp, 0.0)), zero));
    sp = AD3(AD2(t.sp, Vector2(t.cp, 0.0)), D(AD2(t.cp, Vector2(-t.sp, 0.0)), zero));
    ct = AD3(AD2(t.ct, Vector2(0.0, -t.st)), D(zero, AD2(-t.st, Vector2(0.0, -t.ct))));
    st = AD3(AD2(t.st, Vector2(0.0, t.ct)), D(zero, AD2(t.ct, Vector2(0.0, -t.st))));
  }
};

// |h - Q p| and its first three derivatives in (phi_i, theta_i); third[a](b, c)
struct LengthDerivatives {
  double l = 0;
  Vector2 first;
  Matrix2 second;
  std::array<Matrix2, 2> third;
};

LengthDerivatives length_derivatives(const Eigen::Vector3d& h, const Eigen::Vector3d& p, const JointFrame<double>& f) {
  const Eigen::Vector3d r = f.Q * p;
  const std::array<Eigen::Vector3d, 2> e{Eigen::Vector3d::UnitY(), f.yaw_axis};  // pitch, yaw axes in frame i-1
  const Eigen::Vector3d v = h - r;
  std::array<Eigen::Vector3d, 2> v1;
  std::array<std::array<Eigen::Vector3d, 2>, 2> v2;
  std::array<std::array<std::array<Eigen::Vector3d, 2>, 2>, 2> v3;
  for (int a = 0; a < 2; ++a) v1[a] = -e[a].cross(r);
  for (int a = 0; a < 2; ++a)
    for (int b = a; b < 2; ++b) v2[a][b] = v2[b][a] = -e[a].cross(e[b].cross(r));
  for (int a = 0; a < 2; ++a)
    for (int b = a; b < 2; ++b)
      for (int c = b; c < 2; ++c) {
        const Eigen::Vector3d w = -e[a].cross(e[b].cross(e[c].cross(r)));
        v3[a][b][c] = v3[a][c][b] = v3[b][a][c] = v3[b][c][a] = v3[c][a][b] = v3[c][b][a] = w;
      }
  LengthDerivatives d;
  d.l = v.norm();
  for (int a = 0; a < 2; ++a) d.first[a] = v.dot(v1[a]) / d.l;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) d.second(a, b) = (v1[a].dot(v1[b]) + v.dot(v2[a][b]) - d.first[a] * d.first[b]) / d.l;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c)
        d.third[a](b, c) = (v1[a].dot(v2[b][c]) + v1[b].dot(v2[a][c]) + v1[c].dot(v2[a][b]) + v.dot(v3[a][b][c]) -
                            d.second(a, b) * d.first[c] - d.second(a, c) * d.first[b] - d.second(b, c) * d.first[a]) /
                           d.l;
  return d;
}

// sum_a w_a third[a]
Matrix2 contract(const std::array<Matrix2, 2>& third, const Vector2& w) { return w[0] * third[0] + w[1] * third[1]; }

void add_gravity_curvature(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& lambda,
                           Eigen::Ref<MatrixX> out) {
  const Eigen::Vector3d g = gravity_vector(data);
  const int nq = model.nq;
  // the coordinates in chain order: phi_1, theta_1, phi_2, ...
  Eigen::Matrix<double, 3, Eigen::Dynamic> u(3, nq), v(3, nq), P(3, nq + 1), Y(3, nq + 1);
  Eigen::VectorXi index(nq);
  for (int i = 1; i <= model.n; ++i) {
    const Eigen::Vector3d X = data.subtree_first[i] - data.subtree_mass[i] * data.o[i];
    for (int s = 0; s < 2; ++s) {
      const int r = 2 * (i - 1) + s, a = s == 0 ? model.phi(i) : model.theta(i);
      index[r] = a;
      u.col(r) = joint_axis(model, data, a);
      v.col(r) = u.col(r).cross(X);
    }
  }
  P.col(0).setZero();
  for (int r = 0; r < nq; ++r) P.col(r + 1) = P.col(r) + lambda[index[r]] * u.col(r);
  Y.col(nq).setZero();
  for (int r = nq - 1; r >= 0; --r) Y.col(r) = Y.col(r + 1) + lambda[index[r]] * v.col(r);
  for (int rb = 0; rb < nq; ++rb) {
    const Eigen::Vector3d ub = u.col(rb), vb = v.col(rb);
    const Eigen::Vector3d tail = ub.cross(Y.col(rb));  // u_b x Y_b
    for (int ra = 0; ra <= rb; ++ra) {
      const Eigen::Vector3d ua = u.col(ra), Pa = P.col(ra);
      const Eigen::Vector3d w = Pa.cross(ua.cross(vb)) + ua.cross((P.col(rb) - Pa).cross(vb)) + ua.cross(tail);
      const double h = g.dot(w);
      const int a = index[ra], b = index[rb];
      out(a, b) += h;
      if (a != b) out(b, a) += h;
    }
  }
}

}  // namespace

void add_static_curvature(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& lambda,
                          const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out) {
  require(data, stage::kinematics, "add_static_curvature");
  add_gravity_curvature(model, data, lambda, out);
  for (int i = 1; i <= model.n; ++i) {
    const SubsegmentGeometry& g = model.sub[i];
    const JointTrig& t = data.trig[i];
    const JointFrame<double> frame = joint_frame(t.cp, t.sp, t.ct, t.st);
    const int a = model.phi(i), b = model.theta(i);
    const Vector2 w(lambda[a], lambda[b]);
    Matrix2 H = Matrix2::Zero();
    // extension spring: F = -tau(L) grad L, tau = k (L - L0) + F0
    const LengthDerivatives L = length_derivatives(g.anchor_lower, g.anchor_upper, frame);
    const double tau = g.k_ex * (L.l - g.l_spg0) + g.f_spg0;
    const Vector2 gw = L.second * w;  // d (w . grad L) / d(phi, theta)
    H -= g.k_ex * (L.second * w.dot(L.first) + L.first * gw.transpose() + gw * L.first.transpose()) +
         tau * contract(L.third, w);
    // cables: F = -sum (tension through the chord) grad ell
    for (int j = 0; j < kCablesPerSegment; ++j) {
      double through = 0.0;
      for (int k = 0; k < model.n_segments; ++k)
        if (model.seg_end[k] >= i) through += T(j, k);
      if (through == 0.0) continue;
      const LengthDerivatives ell = length_derivatives(g.hole_lower[j], g.hole_upper[j], frame);
      H -= through * contract(ell.third, w);
    }
    // compression spring, by AD3 of its own force
    const TrigAD3 s(t);
    const JointBend<AD3> bend = joint_bend(s.cp, s.sp, s.ct, s.st);
    ForceAD3 cp;
    evaluate_compression_spring(g, bend, cp);
    const AD3 load = w[0] * cp.force[0] + w[1] * cp.force[1];
    for (int x = 0; x < 2; ++x) H.row(x) += load.derivatives()[x].derivatives().transpose();
    out(a, a) += H(0, 0);
    out(a, b) += H(0, 1);
    out(b, a) += H(1, 0);
    out(b, b) += H(1, 1);
  }
}

BendDerivatives bend_derivatives(const TailData& data, int i) {
  require(data, stage::angles, "bend_derivatives");
  const TrigAD2 s(data.trig[i]);
  const JointBend<AD2> bend = joint_bend(s.cp, s.sp, s.ct, s.st);
  BendDerivatives d;
  d.beta = bend.beta.value();
  const AD2 sin_beta = sqrt(bend.sin2);
  for (int x = 0; x < 2; ++x) {
    const AD2 grad = bend.sin_grad[x] / sin_beta;
    d.gradient[x] = grad.value();
    d.hessian.row(x) = grad.derivatives().transpose();
  }
  return d;
}

}  // namespace usrt
