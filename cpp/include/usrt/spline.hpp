// C2 cubic spline through samples of several channels on a common, strictly increasing
// time grid; not-a-knot end conditions (exact for cubics), analytic first and second
// derivatives.
#pragma once

#include <Eigen/Core>

namespace usrt {

// Throws std::invalid_argument unless t has >= 2 finite, strictly increasing samples and y a
// finite row for each (what every interpolant here takes).
void check_samples(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y);

class CubicSpline {
 public:
  CubicSpline() = default;
  // t: samples (>= 2, strictly increasing, finite); y: samples x channels.
  CubicSpline(const Eigen::Ref<const Eigen::VectorXd>& t, const Eigen::Ref<const Eigen::MatrixXd>& y);

  // value, first and second derivative of every channel at t (t within [t_begin, t_end]).
  // With `interval`, the caller's memory of the interval the last call found (any value at
  // first): it is tried, and the next one, before the search, and left at the one found.
  void evaluate(double t, Eigen::Ref<Eigen::VectorXd> value, Eigen::Ref<Eigen::VectorXd> d1,
                Eigen::Ref<Eigen::VectorXd> d2, Eigen::Index* interval = nullptr) const;

  double t_begin() const { return t_[0]; }
  double t_end() const { return t_[t_.size() - 1]; }
  Eigen::Index channels() const { return y_.cols(); }
  const Eigen::VectorXd& knots() const { return t_; }
  const Eigen::MatrixXd& samples() const { return y_; }  // samples x channels, as given

 private:
  Eigen::VectorXd t_;
  Eigen::MatrixXd y_;  // samples x channels
  Eigen::MatrixXd m_;  // second derivatives at the samples
};

}  // namespace usrt
