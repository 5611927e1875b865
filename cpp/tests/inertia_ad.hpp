// Test oracle: the inertia rows -(M(q) qdd + h(q, qd)) written once more for any scalar
// type, so that forward AutoDiff over (q, qd) gives their derivatives independently of
// the spatial-algebra ones in inertia_derivatives.cpp. Same recursion as inertia.cpp; the
// two are tested against each other. base (9 entries: Omega, Omega', A) starts the
// recursion from a moving base; wrench receives the tail's d'Alembert wrench about o_1,
// [moment; force] (6).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "usrt/model.hpp"

namespace usrt {

template <class S>
void inertia_rows_generic(const TailModel& model, const std::vector<S>& q, const std::vector<S>& qd,
                          const Eigen::VectorXd& qdd, std::vector<S>& out, const std::vector<S>* base = nullptr,
                          std::vector<S>* wrench = nullptr) {
  using std::cos;
  using std::sin;
  using V3 = Eigen::Matrix<S, 3, 1>;
  using M3 = Eigen::Matrix<S, 3, 3>;
  const Parameters& p = model.params;
  const int n = model.n;
  std::vector<M3> R(n + 1);
  std::vector<V3> o(n + 1), c(n + 1), rho(n + 1), gam(n + 1), w(n + 1), al(n + 1), ao(n + 1);
  R[0].setIdentity();
  w[0].setZero();
  al[0].setZero();
  V3 a_base = V3::Zero();
  if (base != nullptr) {
    w[0] << (*base)[0], (*base)[1], (*base)[2];
    al[0] << (*base)[3], (*base)[4], (*base)[5];
    a_base << (*base)[6], (*base)[7], (*base)[8];
  }
  for (int i = 1; i <= n; ++i) {
    const S cp = cos(q[model.phi(i)]), sp = sin(q[model.phi(i)]);
    const S ct = cos(q[model.theta(i)]), st = sin(q[model.theta(i)]);
    M3 Q;
    Q << cp, sp * st, sp * ct, S(0.0), ct, -st, -sp, cp * st, cp * ct;
    o[i] = i == 1 ? V3::Zero().eval() : V3(o[i - 1] + S(p.l_j2j) * R[i - 1].col(2));
    rho[i] = R[i - 1].col(1);
    R[i] = R[i - 1] * Q;
    gam[i] = R[i].col(0);
    c[i] = o[i] + S(p.l_j2c) * R[i].col(2);
    const S dphi = qd[model.phi(i)], dtheta = qd[model.theta(i)];
    const V3 w_mid = w[i - 1] + dphi * rho[i];
    w[i] = w_mid + dtheta * gam[i];
    al[i] = al[i - 1] + S(qdd[model.phi(i)]) * rho[i] + S(qdd[model.theta(i)]) * gam[i] +
            dphi * w[i - 1].cross(rho[i]) + dtheta * w_mid.cross(gam[i]);
    if (i == 1) {
      ao[1] = a_base;
    } else {
      const V3 r = o[i] - o[i - 1];
      ao[i] = ao[i - 1] + al[i - 1].cross(r) + w[i - 1].cross(w[i - 1].cross(r));
    }
  }
  V3 f_sum = V3::Zero(), m_sum = V3::Zero();
  for (int i = n; i >= 1; --i) {
    const V3 r = c[i] - o[i];
    const V3 acc = ao[i] + al[i].cross(r) + w[i].cross(w[i].cross(r));
    const V3 Ib = p.inertia[i - 1].cast<S>();
    const V3 Ia = R[i] * Ib.cwiseProduct(R[i].transpose() * al[i]);
    const V3 Iw = R[i] * Ib.cwiseProduct(R[i].transpose() * w[i]);
    const V3 F = -S(p.mass[i - 1]) * acc;
    f_sum += F;
    m_sum += -(Ia + w[i].cross(Iw)) + c[i].cross(F);
    const V3 M = m_sum - o[i].cross(f_sum);
    out[model.phi(i)] = rho[i].dot(M);
    out[model.theta(i)] = gam[i].dot(M);
  }
  if (wrench != nullptr)
    for (int x = 0; x < 3; ++x) {
      (*wrench)[x] = m_sum[x];
      (*wrench)[3 + x] = f_sum[x];
    }
}

}  // namespace usrt
