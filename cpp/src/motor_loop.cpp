#include "usrt/motor_loop.hpp"

#include <cmath>
#include <stdexcept>

namespace usrt {

namespace {

struct Constant {
  double torque;
  double operator()(double, double, double) const { return torque; }
};

struct Profile {
  const TorqueProfile& p;
  double operator()(double, double, double t) const { return p.at(t); }
};

// the one loop, for every kind of load; the state is written back once, at the end (a
// load that throws leaves it as it was)
template <class Load>
int run_loop(MotorLoop& m, int steps, bool quick_stop, double now, const Load& load) {
  const double h = m.h, J = m.inertia, b = m.viscous_friction, kp = m.kp, kd = m.kd, tau_max = m.tau_max;
  const double tau_offset = m.tau_offset, feed = m.feed_forward, offset = m.velocity_offset, period = m.period;
  const double window = m.fe_window, fe_timeout = m.fe_timeout, dv = m.quick_stop_decel * h;
  const double ref_from = m.ref_from;
  double theta = m.theta, omega = m.omega, tau = 0.0, fe_time = m.fe_time;
  double segment_t = m.segment_t, ref_to = m.ref_to, rate = m.ref_rate;
  for (int i = 0; i < steps; ++i) {
    now += h;
    double ref, r;
    if (!quick_stop) {
      segment_t += h;
      // the segment's last substep ends on the next SYNC (to rounding): its rate holds to
      // there, or the reference speed would drop to zero for one substep each cycle
      if (segment_t < period + 0.5 * h) {
        ref = ref_from + rate * segment_t;
        r = feed * rate + offset;
      } else {
        ref = ref_to;
        r = offset;
      }
    } else {  // the reference speed ramps to zero, then holds
      rate = rate > dv ? rate - dv : rate < -dv ? rate + dv : 0.0;
      ref_to += rate * h;
      ref = ref_to;
      r = rate;
    }
    tau = kp * (ref - theta) + kd * (r - omega) + tau_offset;
    if (tau > tau_max)
      tau = tau_max;
    else if (tau < -tau_max)
      tau = -tau_max;
    const double external = load(theta, omega, now);
    omega += h * (tau + external - b * omega) / J;
    theta += h * omega;
    const double e = ref - theta;
    if (e > window || e < -window) {
      fe_time += h;
      if (fe_time > fe_timeout) break;
    } else {
      fe_time = 0.0;
    }
  }
  m.theta = theta, m.omega = omega, m.tau = tau, m.fe_time = fe_time, m.segment_t = segment_t, m.ref_to = ref_to;
  if (quick_stop) m.ref_rate = rate;
  int result = 0;
  if (fe_time > fe_timeout) result |= MotorLoop::kFollowingError;
  if (quick_stop && rate == 0.0 && (omega < 0 ? -omega : omega) * period <= m.rad_per_count) result |= MotorLoop::kAtRest;
  return result;
}

}  // namespace

// std::nearbyint in the default rounding mode: half to even, as Python's round()
long long MotorLoop::position_counts() const {
  const double counts = std::nearbyint(theta / rad_per_count);
  if (!std::isfinite(counts)) throw std::domain_error("MotorLoop: the shaft angle is not finite");
  return static_cast<long long>(counts);
}

int MotorLoop::torque_per_mille() const {
  const double tq = std::nearbyint(1000.0 * tau / rated_torque);
  if (std::isnan(tq)) throw std::domain_error("MotorLoop: the torque is NaN");
  return tq > 32767.0 ? 32767 : tq < -32768.0 ? -32768 : static_cast<int>(tq);
}

int MotorLoop::run(int steps, bool quick_stop, double now, double load_torque) {
  return run_loop(*this, steps, quick_stop, now, Constant{load_torque});
}

int MotorLoop::run(int steps, bool quick_stop, double now, const TorqueProfile& load) {
  return run_loop(*this, steps, quick_stop, now, Profile{load});
}

int MotorLoop::run(int steps, bool quick_stop, double now,
                   const std::function<double(double, double, double)>& load) {
  return run_loop(*this, steps, quick_stop, now, load);
}

}  // namespace usrt
