#include "usrt/quintic_spline.hpp"

#include "usrt/spline.hpp"

#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace usrt {

namespace {
// c(a) of the fourth-derivative terms and its derivative in a
double c(double a) { return (3.0 * a * a * a * a * a - 10.0 * a * a * a + 7.0 * a) / 360.0; }
double dc(double a) { return (15.0 * a * a * a * a - 30.0 * a * a + 7.0) / 360.0; }
constexpr Eigen::Index kSplineSamples = 6;  // fewer: the interpolating polynomial
}  // namespace

QuinticSpline::QuinticSpline(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y)
    : t_(t), y_(y) {
  check_samples(t, y);
  const Eigen::Index n = t.size(), channels = y.cols();

  if (n < kSplineSamples) {  // Vandermonde in the scaled time (t - t_0) / span, then unscaled
    const double span = t[n - 1] - t[0];
    Eigen::MatrixXd V(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index k = 0; k < n; ++k) V(i, k) = std::pow((t[i] - t[0]) / span, static_cast<double>(k));
    poly_ = V.fullPivLu().solve(y);
    for (Eigen::Index k = 0; k < n; ++k) poly_.row(k) /= std::pow(span, static_cast<double>(k));
    return;
  }

  // unknowns interleaved (M_i, Q~_i) with Q~ = hs^2 Q, hs the mean spacing, so that both
  // columns of the system scale alike
  const Eigen::VectorXd h = t.tail(n - 1) - t.head(n - 1);
  const double hs = (t[n - 1] - t[0]) / static_cast<double>(n - 1), w = 1.0 / (hs * hs);
  const auto M = [](Eigen::Index i) { return 2 * i; };
  const auto Q = [](Eigen::Index i) { return 2 * i + 1; };
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<size_t>(12 * n));
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(2 * n, channels);
  Eigen::Index row = 0;
  const auto add = [&](Eigen::Index col, double v) { entries.emplace_back(row, col, v); };
  // the ends: the fifth derivative (Q_i+1 - Q_i) / h_i continuous at knots 1, 2, n-3, n-2
  for (const Eigen::Index j : {Eigen::Index(1), Eigen::Index(2), n - 3, n - 2}) {
    add(Q(j - 1), 1.0 / h[j - 1]);
    add(Q(j), -1.0 / h[j - 1] - 1.0 / h[j]);
    add(Q(j + 1), 1.0 / h[j]);
    ++row;
  }
  for (Eigen::Index i = 1; i + 1 < n; ++i) {
    const double hl = h[i - 1], hr = h[i];
    // s''' continuous
    add(M(i - 1), 1.0 / hl);
    add(M(i), -1.0 / hl - 1.0 / hr);
    add(M(i + 1), 1.0 / hr);
    add(Q(i - 1), -w * hl / 6.0);
    add(Q(i), -w * (hl + hr) / 3.0);
    add(Q(i + 1), -w * hr / 6.0);
    ++row;
    // s' continuous
    add(M(i - 1), hl / 6.0);
    add(M(i), (hl + hr) / 3.0);
    add(M(i + 1), hr / 6.0);
    add(Q(i - 1), -w * 7.0 * hl * hl * hl / 360.0);
    add(Q(i), -w * 8.0 * (hl * hl * hl + hr * hr * hr) / 360.0);
    add(Q(i + 1), -w * 7.0 * hr * hr * hr / 360.0);
    rhs.row(row) = (y.row(i + 1) - y.row(i)) / hr - (y.row(i) - y.row(i - 1)) / hl;
    ++row;
  }
  Eigen::SparseMatrix<double> A(2 * n, 2 * n);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) throw std::runtime_error("QuinticSpline: the knot system is singular");
  const Eigen::MatrixXd x = lu.solve(rhs);
  m_.resize(n, channels);
  q_.resize(n, channels);
  for (Eigen::Index i = 0; i < n; ++i) {
    m_.row(i) = x.row(M(i));
    q_.row(i) = w * x.row(Q(i));
  }
}

void QuinticSpline::evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> d1,
                             Eigen::Ref<Eigen::VectorXd> d2) const {
  const Eigen::Index n = t_.size();
  if (poly_.size() != 0) {  // Horner, with the derivatives
    const double x = t - t_[0];
    for (Eigen::Index ch = 0; ch < y_.cols(); ++ch) {
      double p = 0.0, dp = 0.0, ddp = 0.0;
      for (Eigen::Index k = n - 1; k >= 0; --k) {
        ddp = ddp * x + 2.0 * dp;
        dp = dp * x + p;
        p = p * x + poly_(k, ch);
      }
      value[ch] = p;
      d1[ch] = dp;
      d2[ch] = ddp;
    }
    return;
  }
  // interval i with t_i <= t <= t_{i+1}
  const double* begin = t_.data();
  Eigen::Index i = std::upper_bound(begin, begin + n, t) - begin - 1;
  i = std::clamp<Eigen::Index>(i, 0, n - 2);
  const double h = t_[i + 1] - t_[i], a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  const double h2 = h * h;
  for (Eigen::Index ch = 0; ch < y_.cols(); ++ch) {
    const double y0 = y_(i, ch), y1 = y_(i + 1, ch), m0 = m_(i, ch), m1 = m_(i + 1, ch), q0 = q_(i, ch),
                 q1 = q_(i + 1, ch);
    value[ch] = a * y0 + b * y1 + h2 / 6.0 * ((a * a * a - a) * m0 + (b * b * b - b) * m1) +
                h2 * h2 * (c(a) * q0 + c(b) * q1);
    d1[ch] = (y1 - y0) / h + h / 6.0 * ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) +
             h2 * h * (dc(b) * q1 - dc(a) * q0);
    d2[ch] = a * m0 + b * m1 + h2 / 6.0 * ((a * a * a - a) * q0 + (b * b * b - b) * q1);
  }
}

}  // namespace usrt
