// The quintic spline of a base motion: through its samples, exact for quintics, C4 at its knots
// (its fifth derivative alone jumps), sixth-order accurate, the interpolating polynomial under
// six samples.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "usrt/quintic_spline.hpp"

using namespace usrt;

namespace {

Eigen::VectorXd uneven_knots(int n) {
  Eigen::VectorXd t(n);
  for (int i = 0; i < n; ++i) t[i] = 0.1 * i + 0.03 * std::sin(2.0 * i);
  return t;
}

double smooth(double t) { return std::sin(3.0 * t) + 0.5 * std::cos(7.0 * t); }

struct Sample {
  double value, d1, d2;
};

Sample at(const QuinticSpline& s, double t) {
  Eigen::VectorXd v(1), d1(1), d2(1);
  s.evaluate(t, v, d1, d2);
  return {v[0], d1[0], d2[0]};
}

// s''', s'''' and s''''' at t from one side (side = -1 or +1): within an interval s'' is a cubic,
// so the cubic through four of its values e, 2e, 3e, 4e away gives them exactly
Eigen::Vector3d higher_derivatives(const QuinticSpline& s, double t, int side, double e) {
  Eigen::Matrix4d V;
  Eigen::Vector4d y;
  for (int k = 0; k < 4; ++k) {
    const double x = side * e * (k + 1);
    V.row(k) << 1.0, x, x * x, x * x * x;
    y[k] = at(s, t + x).d2;
  }
  const Eigen::Vector4d c = V.fullPivLu().solve(y);
  return {c[1], 2.0 * c[2], 6.0 * c[3]};
}

}  // namespace

TEST(QuinticSpline, PassesThroughItsSamplesAndIsExactForQuintics) {
  const int n = 14;
  const Eigen::VectorXd t = uneven_knots(n);
  const auto quintic = [](double x) { return 0.3 - 1.1 * x + 2.0 * x * x - 0.7 * std::pow(x, 3) + 0.4 * std::pow(x, 4) - 0.9 * std::pow(x, 5); };
  const auto d1 = [](double x) { return -1.1 + 4.0 * x - 2.1 * x * x + 1.6 * std::pow(x, 3) - 4.5 * std::pow(x, 4); };
  const auto d2 = [](double x) { return 4.0 - 4.2 * x + 4.8 * x * x - 18.0 * std::pow(x, 3); };
  Eigen::MatrixXd y(n, 2);
  for (int i = 0; i < n; ++i) y.row(i) << quintic(t[i]), smooth(t[i]);
  const QuinticSpline s(t, y);
  Eigen::VectorXd v(2), dv(2), ddv(2);
  for (int i = 0; i < n; ++i) {
    s.evaluate(t[i], v, dv, ddv);
    EXPECT_NEAR(v[1], smooth(t[i]), 1e-14);
  }
  for (double x = t[0]; x <= t[n - 1]; x += 0.0371) {
    s.evaluate(x, v, dv, ddv);
    EXPECT_NEAR(v[0], quintic(x), 1e-12) << x;
    EXPECT_NEAR(dv[0], d1(x), 1e-10) << x;
    EXPECT_NEAR(ddv[0], d2(x), 1e-9) << x;
  }
}

TEST(QuinticSpline, IsFourTimesContinuouslyDifferentiableAtItsKnots) {
  const int n = 12;
  const Eigen::VectorXd t = uneven_knots(n);
  Eigen::MatrixXd y(n, 1);
  for (int i = 0; i < n; ++i) y(i, 0) = smooth(t[i]);
  const QuinticSpline s(t, y);
  double fifth_jump = 0.0;
  for (int i = 1; i < n - 1; ++i) {
    const Sample l = at(s, std::nextafter(t[i], -1.0)), r = at(s, t[i]);  // the two intervals' ends
    EXPECT_NEAR(l.value, r.value, 1e-12) << i;
    EXPECT_NEAR(l.d1, r.d1, 1e-10) << i;
    EXPECT_NEAR(l.d2, r.d2, 1e-9) << i;
    const double e = 0.1 * std::min(t[i] - t[i - 1], t[i + 1] - t[i]);
    const Eigen::Vector3d left = higher_derivatives(s, t[i], -1, e), right = higher_derivatives(s, t[i], 1, e);
    EXPECT_NEAR(left[0], right[0], 1e-6 * (1.0 + std::abs(left[0]))) << "s''' at knot " << i;
    EXPECT_NEAR(left[1], right[1], 1e-5 * (1.0 + std::abs(left[1]))) << "s'''' at knot " << i;
    fifth_jump = std::max(fifth_jump, std::abs(left[2] - right[2]));
  }
  EXPECT_GT(fifth_jump, 1.0);  // the fifth derivative does jump: the stencil sees across a knot
}

TEST(QuinticSpline, ConvergesAtTheSixthOrder) {
  double previous = 0.0;
  for (int n : {21, 41, 81}) {
    const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 2.0);
    Eigen::MatrixXd y(n, 1);
    for (int i = 0; i < n; ++i) y(i, 0) = smooth(t[i]);
    const QuinticSpline s(t, y);
    double error = 0.0;
    for (double x = 0.0; x <= 2.0; x += 0.00173) error = std::max(error, std::abs(at(s, x).value - smooth(x)));
    if (previous > 0.0) {
      EXPECT_GT(previous / error, 40.0) << n;  // 2^6 = 64 in the limit
    }
    previous = error;
  }
}

TEST(QuinticSpline, UnderSixSamplesIsTheInterpolatingPolynomial) {
  const auto cubic = [](double x) { return 1.0 - 2.0 * x + 0.5 * x * x + 3.0 * x * x * x; };
  for (int n : {2, 3, 4, 5}) {
    const Eigen::VectorXd t = uneven_knots(n).array() + 1.0;
    Eigen::MatrixXd y(n, 1);
    for (int i = 0; i < n; ++i) y(i, 0) = n >= 4 ? cubic(t[i]) : 2.0 - 0.5 * t[i];
    const QuinticSpline s(t, y);
    for (double x = t[0]; x <= t[n - 1]; x += 0.013) {
      const Sample p = at(s, x);
      if (n >= 4) {
        EXPECT_NEAR(p.value, cubic(x), 1e-11) << n;
        EXPECT_NEAR(p.d1, -2.0 + x + 9.0 * x * x, 1e-9) << n;
        EXPECT_NEAR(p.d2, 1.0 + 18.0 * x, 1e-8) << n;
      } else {
        EXPECT_NEAR(p.value, 2.0 - 0.5 * x, 1e-13) << n;
        EXPECT_NEAR(p.d1, -0.5, 1e-12) << n;
        EXPECT_NEAR(p.d2, 0.0, 1e-10) << n;
      }
    }
  }
}

TEST(QuinticSpline, RefusesBadSamples) {
  Eigen::VectorXd t(3);
  t << 0.0, 1.0, 1.0;
  EXPECT_THROW(QuinticSpline(t, Eigen::MatrixXd::Zero(3, 1)), std::invalid_argument);
  t << 0.0, 1.0, 2.0;
  EXPECT_THROW(QuinticSpline(t, Eigen::MatrixXd::Zero(2, 1)), std::invalid_argument);
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(3, 1);
  y(1, 0) = std::nan("");
  EXPECT_THROW(QuinticSpline(t, y), std::invalid_argument);
  EXPECT_THROW(QuinticSpline(t.head(1), Eigen::MatrixXd::Zero(1, 1)), std::invalid_argument);
}
