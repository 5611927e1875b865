// C4 quintic spline through samples of several channels on a common, strictly increasing time
// grid, with its first and second derivatives; what a base motion's pose is interpolated with,
// so that the base's accelerations (second derivatives) are twice continuously differentiable
// and the integrator meets no kink in them at the samples.
//
// Per interval [t_i, t_i+1] (h, a = (t_i+1 - t) / h, b = 1 - a) the spline is written with the
// second and fourth derivatives at the knots, M_i and Q_i:
//   s = a y_i + b y_i+1 + h^2/6 [(a^3 - a) M_i + (b^3 - b) M_i+1] + h^4 [c(a) Q_i + c(b) Q_i+1],
//   c(a) = (3 a^5 - 10 a^3 + 7 a) / 360,
// so s, s'' and s'''' = a Q_i + b Q_i+1 are continuous by construction; continuity of s' and
// s''' at the interior knots gives two equations each, and the ends take the fifth derivative
// continuous at the two knots next to each end (not-a-knot twice: exact for quintics). The
// banded system is solved once, sparse LU. Under six samples the spline is the one
// interpolating polynomial (degree samples - 1), smooth throughout.
#pragma once

#include <Eigen/Core>

namespace usrt {

class QuinticSpline {
 public:
  QuinticSpline() = default;
  // t: samples (>= 2, strictly increasing, finite); y: samples x channels.
  QuinticSpline(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y);

  // value, first and second derivative of every channel at t (t within [t_begin, t_end])
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> d1,
                Eigen::Ref<Eigen::VectorXd> d2) const;

  double t_begin() const { return t_[0]; }
  double t_end() const { return t_[t_.size() - 1]; }

 private:
  Eigen::VectorXd t_;
  Eigen::MatrixXd y_;  // samples x channels
  Eigen::MatrixXd m_;  // second derivatives at the samples
  Eigen::MatrixXd q_;  // fourth derivatives at the samples
  Eigen::MatrixXd poly_;  // under six samples: the polynomial's coefficients in (t - t_0), rows by power
};

}  // namespace usrt
