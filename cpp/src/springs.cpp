#include "usrt/springs.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "usrt/forward.hpp"
#include "usrt/gravity.hpp"
#include "usrt/kinematics.hpp"

namespace usrt {

std::vector<double> zero_actuation_stiffness(const Parameters& params) {
  const TailModel model(params);
  TailData data(model);
  const VectorX q = VectorX::Zero(model.nq);
  forward_kinematics(model, data, q);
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

PrescribedTensions prescribed_tensions(const TailModel& model, const Eigen::Ref<const MatrixX>& configurations,
                                       int cable_a, int cable_b, TensionRows rows) {
  if (configurations.cols() != model.nq)
    throw std::invalid_argument("configurations: expected " + std::to_string(model.nq) + " columns, got " +
                                std::to_string(configurations.cols()));
  if (cable_a < 0 || cable_a > 2 || cable_b < 0 || cable_b > 2 || cable_a == cable_b)
    throw std::invalid_argument("cables: expected two different cable indices in 0..2");
  const int n = model.n, N = static_cast<int>(configurations.rows());
  const int per = rows == TensionRows::both ? 2 : 1;
  PrescribedTensions out{MatrixX(N, per * n), MatrixX(N, per * n)};
  TailData data(model);
  VectorX gravity(model.nq), q(model.nq);
  for (int s = 0; s < N; ++s) {
    q = configurations.row(s).transpose();
    check_configuration(model, q, "configurations row");
    forward_position(model, data, q);
    gravity.setZero();
    add_gravity_forces(model, data, gravity);
    for (int i = 1; i <= n; ++i) {
      const SubsegmentState& sub = data.sub[i];
      const double k_model = model.params.k_ex[i - 1];
      // rows of gravity + springs + stop with the extension spring's k set to zero, and per unit k
      const double stretch = sub.extension.length - model.params.l_spg0;
      const Vector2 unit = -stretch * sub.extension.dlength;
      const Vector2 local = sub.extension.force + sub.compression.force + sub.stop.force;
      const Vector2 rest = Vector2(gravity[model.phi(i)], gravity[model.theta(i)]) + local - k_model * unit;
      // cable rows per unit tension: -d ell / d(phi, theta)
      const Vector2 mA = -sub.chords.dell[cable_a], mB = -sub.chords.dell[cable_b];
      if (rows == TensionRows::pitch_shared) {
        const double m = 0.5 * (mA[0] + mB[0]);
        if (std::abs(m) < 1e-12)
          throw std::domain_error("prescribed_tensions: configuration " + std::to_string(s) + ", joint " +
                                  std::to_string(i) + ": the cables have no pitch lever");
        out.a(s, i - 1) = -rest[0] / m;
        out.b(s, i - 1) = -unit[0] / m;
      } else {
        Matrix2 A;
        A.col(0) = mA;
        A.col(1) = mB;
        const double det = A.determinant();
        if (std::abs(det) < 1e-12 * A.squaredNorm())
          throw std::domain_error("prescribed_tensions: configuration " + std::to_string(s) + ", joint " +
                                  std::to_string(i) + ": cables " + std::to_string(cable_a + 1) + " and " +
                                  std::to_string(cable_b + 1) + " cannot balance both rows (singular)");
        const Matrix2 inv = A.inverse();
        out.a.block<1, 2>(s, 2 * (i - 1)) = (inv * -rest).transpose();
        out.b.block<1, 2>(s, 2 * (i - 1)) = (inv * -unit).transpose();
      }
    }
  }
  return out;
}

}  // namespace usrt
