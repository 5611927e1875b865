#include "usrt/inertia_derivatives.hpp"

#include <vector>

namespace usrt {

namespace {
using Eigen::Vector3d;

// a spatial vector as its two 3-vectors: motion [w; v at the origin] or force [moment
// about the origin; force]
struct Vec6 {
  Vector3d top = Vector3d::Zero(), bottom = Vector3d::Zero();
  Vec6 operator+(const Vec6& o) const { return {top + o.top, bottom + o.bottom}; }
  Vec6 operator-(const Vec6& o) const { return {top - o.top, bottom - o.bottom}; }
  Vec6 operator*(double c) const { return {c * top, c * bottom}; }
  Vec6& operator+=(const Vec6& o) {
    top += o.top, bottom += o.bottom;
    return *this;
  }
  double dot(const Vec6& f) const { return top.dot(f.top) + bottom.dot(f.bottom); }  // motion . force
};

inline Vec6 cross_motion(const Vec6& a, const Vec6& b) {
  return {a.top.cross(b.top), a.top.cross(b.bottom) + a.bottom.cross(b.top)};
}

inline Vec6 cross_force(const Vec6& a, const Vec6& f) {
  return {a.top.cross(f.top) + a.bottom.cross(f.bottom), a.top.cross(f.bottom)};
}

// one rigid body's spatial inertia about the origin: mass, centre of mass, rotational
// inertia about the centre of mass (world frame)
struct Body {
  double m = 0;
  Vector3d c = Vector3d::Zero();
  Eigen::Matrix3d Ic = Eigen::Matrix3d::Zero();
  Vec6 operator*(const Vec6& x) const {  // momentum of the motion x
    const Vector3d p = m * (x.bottom + x.top.cross(c));
    return {Ic * x.top + c.cross(p), p};
  }
};
}  // namespace

void inertia_row_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                             const Eigen::Ref<const VectorX>& qdd, Eigen::Ref<MatrixX> d_dq,
                             Eigen::Ref<MatrixX> d_dqd) {
  const int n = model.n, nr = 2 * n;
  // chain order r: coordinate index, axis, velocity and acceleration after it; V[-1] = A[-1] = 0
  std::vector<int> coord(nr);
  std::vector<Vec6> S(nr), V(nr + 1), A(nr + 1);  // V[r + 1] is V_r
  for (int r = 0; r < nr; ++r) {
    const int i = r / 2 + 1;
    const int a = r % 2 == 0 ? model.phi(i) : model.theta(i);
    coord[r] = a;
    const Vector3d& u = joint_axis(model, data, a);
    S[r] = {u, data.o[i].cross(u)};
    V[r + 1] = V[r] + S[r] * qd[a];
    A[r + 1] = A[r] + S[r] * qdd[a] + cross_motion(V[r], S[r]) * qd[a];
  }
  // bodies: body i (1..n) sits at chain position r = 2 i - 1; I A and I V of each
  std::vector<Body> body(n + 1);
  std::vector<Vec6> IA(n + 1), IV(n + 1);
  std::vector<Vec6> f_after(nr);  // sum of F_i over the bodies after coordinate r
  Vec6 f_sum;
  for (int i = n; i >= 1; --i) {
    const Eigen::Matrix3d& R = data.R[i];
    body[i] = {model.params.mass[i - 1], data.c[i], R * model.params.inertia[i - 1].asDiagonal() * R.transpose()};
    IA[i] = body[i] * A[2 * i];
    IV[i] = body[i] * V[2 * i];
    f_sum += IA[i] + cross_force(V[2 * i], IV[i]);
    f_after[2 * i - 1] = f_sum;
    f_after[2 * i - 2] = f_sum;
  }

  // tau_r = S_r . f_after[r]; the rows are -tau. Per body, the rotation of its inertia
  // cancels the rigid part of dA and dV, which leaves (with W = V_{b-1}, A_b = A_{b-1})
  //   dF/dq_b  = S_b x* I A + dV x* I V + V x* (S_b x* I V) - I (S_b x A_b + (S_b x W) x (V - W)) - V x* I (S_b x W),
  //   dF/dqd_b = I (S_b x (V - 2 W)) + S_b x* I V + V x* I S_b,  with dV = S_b x (V - W).
  std::vector<Vec6> dq_after(nr), dqd_after(nr);  // d f_after[r] / d(q_b, qd_b), for r >= b
  for (int b = 0; b < nr; ++b) {
    const Vec6& Sb = S[b];
    const Vec6& W = V[b];
    const Vec6 Sb_x_W = cross_motion(Sb, W), Sb_x_Ab = cross_motion(Sb, A[b]);
    Vec6 sq, sqd;
    for (int i = n; 2 * i - 1 >= b; --i) {
      const Body& B = body[i];
      const Vec6& Vi = V[2 * i];
      const Vec6 rel = Vi - W;
      const Vec6 dV = cross_motion(Sb, rel);
      sq += cross_force(Sb, IA[i]) + cross_force(dV, IV[i]) + cross_force(Vi, cross_force(Sb, IV[i])) -
            B * (Sb_x_Ab + cross_motion(Sb_x_W, rel)) - cross_force(Vi, B * Sb_x_W);
      sqd += B * (dV - Sb_x_W) + cross_force(Sb, IV[i]) + cross_force(Vi, B * Sb);
      dq_after[2 * i - 1] = dq_after[2 * i - 2] = sq;
      dqd_after[2 * i - 1] = dqd_after[2 * i - 2] = sqd;
    }
    const int cb = coord[b];
    for (int r = 0; r < nr; ++r) {
      const int k = r > b ? r : b;  // bodies before b do not move with q_b
      const int row = coord[r];
      double dq = S[r].dot(dq_after[k]);
      if (r > b) dq += cross_motion(Sb, S[r]).dot(f_after[r]);
      d_dq(row, cb) = -dq;
      d_dqd(row, cb) = -S[r].dot(dqd_after[k]);
    }
  }
}

}  // namespace usrt
