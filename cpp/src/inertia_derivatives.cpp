#include "usrt/inertia_derivatives.hpp"

#include <vector>

#include "usrt/kinematics.hpp"
#include "usrt/spatial.hpp"

namespace usrt {

namespace {
using Eigen::Matrix3d;
using Eigen::Vector3d;
using spatial::cross_force;
using spatial::cross_motion;
using spatial::Matrix6;
using spatial::skew;
using spatial::Vector6;

// Psi = I (V x) + (V x)^T I for a body (I symmetric, (V x) = [w 0; v w] with w, v the
// cross-product matrices of V's parts) is symmetric with a zero lower-right block:
//   Psi = [T, k x; -k x, 0],  T = A w - w A + m (C v + v C),  k = m (c x omega - v_lin),
// where A is the upper-left block of I and C the cross-product matrix of the centre of
// mass. Sums over bodies keep the form.
struct Psi {
  Matrix3d T = Matrix3d::Zero();
  Vector3d k = Vector3d::Zero();
  Vector6 operator*(const Vector6& x) const {
    return spatial::join(T * x.head<3>() + k.cross(x.tail<3>()), -k.cross(x.head<3>()));
  }
};

}  // namespace

void inertia_row_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                             const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> d_dq,
                             Eigen::Ref<MatrixX> d_dqd, BaseDerivatives* base) {
  require(data, stage::kinematics, "inertia_row_derivatives");
  const int n = model.n, nr = 2 * n;
  // chain order r (phi_1, theta_1, phi_2, ...): coordinate index, axis, and the velocity and
  // acceleration before it (V[r], A[r]; V[r + 1] is after it)
  std::vector<int> coord(nr);
  std::vector<Vector6> S(nr), V(nr + 1), A(nr + 1);
  V[0] = spatial::join(data.base.angular_velocity, Vector3d::Zero());
  A[0] = spatial::join(data.base.angular_acceleration, data.base.acceleration);
  for (int r = 0; r < nr; ++r) {
    const int i = r / 2 + 1;
    const int a = r % 2 == 0 ? model.phi(i) : model.theta(i);
    coord[r] = a;
    const Vector3d& u = joint_axis(model, data, a);
    S[r] = spatial::join(u, data.o[i].cross(u));
    V[r + 1] = V[r] + S[r] * qd[a];
    A[r + 1] = A[r] + S[r] * qdd[a] + cross_motion(V[r], S[r]) * qd[a];
  }
  // per joint j, sums over the bodies j..n (body i moves with both coordinates of joint i):
  // inertia Ic, momentum I V, force F = I A + V x* I V, and Psi = I (V x) - (V x*) I
  std::vector<Matrix6> Ic(n + 2, Matrix6::Zero());
  std::vector<Psi> psi(n + 2);
  std::vector<Vector6> P_IV(n + 2, Vector6::Zero()), P_F(n + 2, Vector6::Zero());
  for (int i = n; i >= 1; --i) {
    const Matrix3d& R = data.R[i];
    const double m = model.params.mass[i - 1];
    const Vector3d& c = data.c[i];
    const Matrix6 I = spatial::inertia(m, c, R * model.params.inertia[i - 1].asDiagonal() * R.transpose());
    const Vector6& Vi = V[2 * i];
    const Vector6 IV = I * Vi;
    Ic[i] = Ic[i + 1] + I;
    P_IV[i] = P_IV[i + 1] + IV;
    P_F[i] = P_F[i + 1] + I * A[2 * i] + cross_force(Vi, IV);
    const Matrix3d top = I.topLeftCorner<3, 3>(), w = skew(Vi.head<3>()), v = skew(Vi.tail<3>()), C = skew(c);
    psi[i].T = psi[i + 1].T + top * w - w * top + m * (C * v + v * C);
    psi[i].k = psi[i + 1].k + m * (c.cross(Vi.head<3>()) - Vi.tail<3>());
  }

  // Differentiating tau_r = S_r . sum_{i after r} F_i (header) and summing over the bodies
  // with the Jacobi identity (a x b) x* f = a x* (b x* f) - b x* (a x* f) leaves, with
  // W = V_{b-1}, X_b = S_b x W, Z_b = S_b x A_{b-1} - X_b x W and the sums from the joint of k:
  //   d(sum F)/dq_b  = S_b x* P_F - X_b x* P_IV - Ic Z_b + Psi X_b,
  //   d(sum F)/dqd_b = -Psi S_b - 2 Ic X_b + S_b x* P_IV,
  // taken at k = b for the rows r <= b. For r > b, with dS_r/dq_b = S_b x S_r, these become
  // dot products of per-row vectors beta_r = Ic S_r, gamma_r = S_r x* P_IV + Psi^T S_r
  // with X_b, Z_b and S_b:
  //   d tau_r/dq_b = gamma_r . X_b - beta_r . Z_b,   d tau_r/dqd_b = -(gamma_r . S_b + 2 beta_r . X_b).
  std::vector<Vector6> beta(nr), gamma(nr);
  for (int r = 0; r < nr; ++r) {
    const int j = r / 2 + 1;
    beta[r] = Ic[j] * S[r];
    gamma[r] = cross_force(S[r], P_IV[j]) + psi[j] * S[r];  // Psi is symmetric
  }
  if (base != nullptr) {
    base->rows_domega.resize(model.nq, 3);
    base->coupling.resize(6, model.nq);
    base->force_dq.resize(6, model.nq);
    base->force_dqd.resize(6, model.nq);
    base->force_domega.resize(6, 3);
  }
  for (int b = 0; b < nr; ++b) {
    const int j = b / 2 + 1, cb = coord[b];
    const Vector6& Sb = S[b];
    const Vector6 Xb = cross_motion(Sb, V[b]);
    const Vector6 Zb = cross_motion(Sb, A[b]) - cross_motion(Xb, V[b]);
    const Vector6 dF_dq = cross_force(Sb, P_F[j]) - cross_force(Xb, P_IV[j]) - Ic[j] * Zb + psi[j] * Xb;
    const Vector6 dF_dqd = cross_force(Sb, P_IV[j]) - psi[j] * Sb - 2.0 * (Ic[j] * Xb);
    // the rows are -tau
    for (int r = 0; r <= b; ++r) {
      d_dq(coord[r], cb) = -S[r].dot(dF_dq);
      d_dqd(coord[r], cb) = -S[r].dot(dF_dqd);
    }
    for (int r = b + 1; r < nr; ++r) {
      d_dq(coord[r], cb) = beta[r].dot(Zb) - gamma[r].dot(Xb);
      d_dqd(coord[r], cb) = gamma[r].dot(Sb) + 2.0 * beta[r].dot(Xb);
    }
    if (base != nullptr) {  // bodies before joint j do not move with q_b: the total's derivative is the sum's from j
      base->force_dq.col(cb) = dF_dq;
      base->force_dqd.col(cb) = dF_dqd;
    }
  }
  if (base == nullptr) return;
  base->inertia = Ic[1];
  for (int k = 0; k < 3; ++k) {
    const Vector6 x = Vector6::Unit(k);
    const Vector6 x_V0 = cross_motion(x, V[0]);
    for (int r = 0; r < nr; ++r) {
      const int j = r / 2 + 1;
      base->rows_domega(coord[r], k) = -S[r].dot(cross_force(x, P_IV[j]) - psi[j] * x - Ic[j] * x_V0);
    }
    base->force_domega.col(k) = cross_force(x, P_IV[1]) - psi[1] * x - Ic[1] * x_V0;
  }
  for (int r = 0; r < nr; ++r) base->coupling.col(coord[r]) = beta[r];
}

}  // namespace usrt
