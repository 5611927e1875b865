#include "usrt/torque_profile.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace usrt {

TorqueProfile::TorqueProfile(std::vector<double> t, std::vector<double> torque, double offset_)
    : offset(offset_), t_(std::move(t)), y_(std::move(torque)) {
  if (t_.empty() || t_.size() != y_.size())
    throw std::invalid_argument("the load profile needs 1-D time and value arrays of the same length (got " +
                                std::to_string(t_.size()) + " times, " + std::to_string(y_.size()) + " values)");
  for (std::size_t i = 0; i < t_.size(); ++i) {
    if (!std::isfinite(t_[i]) || !std::isfinite(y_[i]))
      throw std::invalid_argument("the load profile holds NaN or inf (sample " + std::to_string(i) + ")");
    if (i > 0 && !(t_[i] > t_[i - 1]))
      throw std::invalid_argument("the load profile's times must increase strictly (sample " + std::to_string(i) +
                                  ")");
  }
}

double TorqueProfile::at(double t) const {
  t -= offset;
  if (t <= t_.front()) return y_.front();
  if (t >= t_.back()) return y_.back();
  std::size_t k = k_;
  if (t < t_[k]) k = 0;
  while (t_[k + 1] < t) ++k;
  k_ = k;
  return y_[k] + (t - t_[k]) / (t_[k + 1] - t_[k]) * (y_[k + 1] - y_[k]);
}

}  // namespace usrt
