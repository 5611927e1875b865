#include "usrt/spline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace usrt {

void check_samples(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y) {
  const Eigen::Index n = t.size();
  if (n < 2) throw std::invalid_argument("trajectory: needs at least 2 samples, got " + std::to_string(n));
  if (y.rows() != n)
    throw std::invalid_argument("trajectory: " + std::to_string(y.rows()) + " rows of values for " +
                                std::to_string(n) + " times");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(t[i])) throw std::invalid_argument("trajectory: t[" + std::to_string(i) + "] is not finite");
    if (i > 0 && !(t[i] > t[i - 1]))
      throw std::invalid_argument("trajectory: t[" + std::to_string(i) + "] does not increase");
  }
  if (!y.allFinite()) throw std::invalid_argument("trajectory: values are not all finite");
}

CubicSpline::CubicSpline(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y)
    : t_(t), y_(y) {
  check_samples(t, y);
  const Eigen::Index n = t.size();
  m_.setZero(n, y.cols());
  if (n == 2) return;  // a straight line
  Eigen::VectorXd h = t.tail(n - 1) - t.head(n - 1);
  if (n == 3) {  // one parabola: equal, constant second derivatives
    for (Eigen::Index c = 0; c < y.cols(); ++c) {
      const double s0 = (y(1, c) - y(0, c)) / h[0], s1 = (y(2, c) - y(1, c)) / h[1];
      m_.col(c).setConstant(2.0 * (s1 - s0) / (h[0] + h[1]));
    }
    return;
  }
  // interior equations h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (s_i - s_{i-1}),
  // with not-a-knot ends M_0 = ((h0 + h1) M_1 - h0 M_2) / h1 (and mirrored) substituted:
  // a tridiagonal system in M_1 .. M_{n-2}, solved by the Thomas algorithm for all channels.
  const Eigen::Index k = n - 2;
  Eigen::VectorXd sub(k), diag(k), sup(k);
  for (Eigen::Index i = 1; i <= k; ++i) {
    sub[i - 1] = h[i - 1];
    diag[i - 1] = 2.0 * (h[i - 1] + h[i]);
    sup[i - 1] = h[i];
  }
  const double h0 = h[0], h1 = h[1], hl = h[n - 2], hm = h[n - 3];
  diag[0] += h0 * (h0 + h1) / h1;
  sup[0] -= h0 * h0 / h1;
  diag[k - 1] += hl * (hl + hm) / hm;
  sub[k - 1] -= hl * hl / hm;
  Eigen::MatrixXd rhs(k, y.cols());
  for (Eigen::Index i = 1; i <= k; ++i)
    rhs.row(i - 1) = 6.0 * ((y.row(i + 1) - y.row(i)) / h[i] - (y.row(i) - y.row(i - 1)) / h[i - 1]);
  // forward sweep
  for (Eigen::Index i = 1; i < k; ++i) {
    const double w = sub[i] / diag[i - 1];
    diag[i] -= w * sup[i - 1];
    rhs.row(i) -= w * rhs.row(i - 1);
  }
  Eigen::MatrixXd M(k, y.cols());
  M.row(k - 1) = rhs.row(k - 1) / diag[k - 1];
  for (Eigen::Index i = k - 2; i >= 0; --i) M.row(i) = (rhs.row(i) - sup[i] * M.row(i + 1)) / diag[i];
  m_.middleRows(1, k) = M;
  m_.row(0) = ((h0 + h1) * M.row(0) - h0 * M.row(1)) / h1;
  m_.row(n - 1) = ((hl + hm) * M.row(k - 1) - hl * M.row(k - 2)) / hm;
}

void CubicSpline::evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> d1,
                           Eigen::Ref<Eigen::VectorXd> d2, Eigen::Index* interval) const {
  const Eigen::Index n = t_.size();
  // interval i with t_i <= t < t_{i+1}, the first and last open outwards (the search's answer
  // clamped to [0, n - 2]); an integrator's times mostly stay in the interval or step to the next
  auto holds = [&](Eigen::Index i) {
    return i >= 0 && i <= n - 2 && (i == 0 || t_[i] <= t) && (i == n - 2 || t < t_[i + 1]);
  };
  Eigen::Index i = interval != nullptr ? *interval : -1;
  if (!holds(i) && !holds(++i)) {
    const double* begin = t_.data();
    i = std::upper_bound(begin, begin + n, t) - begin - 1;
    i = std::clamp<Eigen::Index>(i, 0, n - 2);
  }
  if (interval != nullptr) *interval = i;
  const double h = t_[i + 1] - t_[i], a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
  for (Eigen::Index c = 0; c < y_.cols(); ++c) {
    const double y0 = y_(i, c), y1 = y_(i + 1, c), m0 = m_(i, c), m1 = m_(i + 1, c);
    value[c] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
    d1[c] = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
    d2[c] = a * m0 + b * m1;
  }
}

}  // namespace usrt
