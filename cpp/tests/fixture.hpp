// Shared test helpers: a default tail, seeded random states, central differences.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <functional>
#include <random>

#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/model.hpp"

namespace usrt::test {

inline VectorX random_q(std::mt19937& rng, int nq, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  VectorX q(nq);
  for (int a = 0; a < nq; ++a) q[a] = u(rng);
  return q;
}

// d f / d q by central differences, f: R^nq -> R^m.
inline MatrixX central_difference(const std::function<VectorX(const VectorX&)>& f, const VectorX& q,
                                  double h = 1e-6) {
  const VectorX f0 = f(q);
  MatrixX D(f0.size(), q.size());
  for (Eigen::Index a = 0; a < q.size(); ++a) {
    VectorX qp = q, qm = q;
    qp[a] += h;
    qm[a] -= h;
    D.col(a) = (f(qp) - f(qm)) / (2 * h);
  }
  return D;
}

// delta(q), 3 x n_segments, evaluated in d
inline MatrixX displacements(const TailModel& m, TailData& d, const VectorX& q) {
  forward_position(m, d, q);
  MatrixX delta(3, m.n_segments);
  cable_displacements(m, d, delta);
  return delta;
}
inline MatrixX displacements(const TailModel& m, const VectorX& q) {
  TailData d(m);
  return displacements(m, d, q);
}

inline double max_abs(const MatrixX& m) { return m.cwiseAbs().maxCoeff(); }

// |a - b| <= tol * max(1, |b|) entrywise, with the worst entry in the message
inline ::testing::AssertionResult near(const MatrixX& a, const MatrixX& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return ::testing::AssertionFailure() << "shape mismatch";
  const double scale = std::max(1.0, max_abs(b));
  const double err = max_abs(a - b);
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max error " << err << " > " << tol << " * " << scale;
}

}  // namespace usrt::test
