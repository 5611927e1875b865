// A load torque over time from samples: the cable tension a simulated drive's motor feels
// (firmware_sim's planned tensions), linear between the samples and held outside them.
#pragma once

#include <cstddef>
#include <vector>

namespace usrt {

class TorqueProfile {
 public:
  // t strictly increasing, as many torques (N m) as times, all finite; offset: the module
  // time of sample time 0. Throws std::invalid_argument naming what is wrong.
  TorqueProfile(std::vector<double> t, std::vector<double> torque, double offset = 0.0);

  // The torque at module time t (sample time t - offset).
  double at(double t) const;

  const std::vector<double>& times() const { return t_; }
  const std::vector<double>& torques() const { return y_; }

  double offset;  // s, module time of sample time 0 (may be set once a run starts)

 private:
  std::vector<double> t_, y_;
  mutable std::size_t k_ = 0;  // the interval of the last call: a loop asks at increasing times
};

}  // namespace usrt
