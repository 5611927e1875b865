// The motor and position loop of a simulated CiA 402 drive (firmware_sim's SimulatedDrive)
// over the loop's substeps between two calls, in cyclic synchronous position (CSP):
//
//   J w' = tau + tau_load(theta, w, t) - b w                      (SI, at the motor shaft)
//   tau  = clamp(Kp (ref - theta) + Kd (r - w) + tau_offset, +-tau_max)
//
// integrated semi-implicitly (w first, then theta with the new w) at h = 1 / loop rate.
// ref runs linearly along the cycle's segment, from ref_from at ref_rate, and holds at
// ref_to once the segment's period is over; r = feed_forward * ref_rate + velocity_offset
// along it, velocity_offset after it. In QUICK STOP ACTIVE the reference speed ramps to 0
// by decel * h a substep and ref_to follows it (r = ref_rate). The following error ref -
// theta outside +-fe_window for longer than fe_timeout ends the run at that substep.
// The state machine, the brake and the faults' reactions stay with the caller.
#pragma once

#include <functional>

#include "usrt/torque_profile.hpp"

namespace usrt {

struct MotorLoop {
  // settings (the motor's and the drive's objects; the caller sets them when they change)
  double inertia = 2e-5;              // kg m^2, J
  double viscous_friction = 1e-4;     // N m s / rad, b
  double kp = 0.0, kd = 0.0;          // N m / rad, N m s / rad
  double tau_max = 0.0;               // N m, the lower of the power stage's and 0x6072
  double h = 5e-4;                    // s, one substep
  double period = 4e-3;               // s, the interpolation period (0x60C2)
  double feed_forward = 1.0;          // the drive's velocity feed-forward (0x2101 / 1000)
  double fe_window = 0.0;             // rad, 0x6065
  double fe_timeout = 0.0;            // s, 0x6066
  double quick_stop_decel = 0.0;      // rad/s^2, 0x6085
  double rad_per_count = 1.0;         // the encoder's count; the shaft moving less a period is at rest
  double rated_torque = 1.0;          // N m, 0x6076: what the torque actual is per mille of

  // state (carried from one run to the next)
  double theta = 0.0, omega = 0.0;    // rad, rad/s
  double tau = 0.0;                   // N m, the last substep's motor torque (0 after no substep)
  double ref_from = 0.0, ref_to = 0.0;  // rad, the segment's ends
  double ref_rate = 0.0;              // rad/s, along the segment (the ramping speed in a quick stop)
  double segment_t = 0.0;             // s into the segment
  double fe_time = 0.0;               // s the following error has been out of the window

  // inputs of the cycle (from the last RPDOs)
  double tau_offset = 0.0;            // N m, 0x60B2
  double velocity_offset = 0.0;       // rad/s, 0x60B1

  // run()'s result, bits
  static constexpr int kFollowingError = 1;  // out of the window past fe_timeout: the run stopped there
  static constexpr int kAtRest = 2;          // quick stop: the ramp is over and the shaft moves < a count a period

  // What the drive reports: position actual (0x6064, counts, rounded half to even) and
  // torque actual (0x6077, per mille of the rated torque, saturated to 16 bits).
  long long position_counts() const;
  int torque_per_mille() const;

  // A new CSP segment from where the last one ends to `target` (rad) over the period,
  // with the cycle's offsets (N m, rad/s).
  void segment(double target, double torque_offset, double speed_offset) {
    ref_from = ref_to;
    ref_to = target;
    ref_rate = (target - ref_from) / period;
    segment_t = 0.0;
    tau_offset = torque_offset;
    velocity_offset = speed_offset;
  }

  // `steps` substeps from module time `now` (each substep's load at its end time), the
  // load a constant torque, a profile over module time, or any function (theta, w, t).
  int run(int steps, bool quick_stop, double now, double load_torque);
  int run(int steps, bool quick_stop, double now, const TorqueProfile& load);
  int run(int steps, bool quick_stop, double now, const std::function<double(double, double, double)>& load);
};

}  // namespace usrt
