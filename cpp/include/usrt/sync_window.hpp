// How a simulated CiA 402 drive (firmware_sim) judges the SYNC against its interpolation
// period (0x60C2): over the last kSize intervals, each on time within kTolerance of the
// period or not. It locks on with most of the window on time, or with a full window whose
// median interval is the period (a jittery producer's period is still the period, as a
// drive's PLL averages it); it lets go only when none of the window is on time and its
// mean interval is not the period either (a wrong period, not a late SYNC and the burst
// after it, nor a stalled host's jitter).
#pragma once

namespace usrt {

class SyncWindow {
 public:
  static constexpr int kSize = 8;
  static constexpr double kTolerance = 0.10;  // of the period

  // One SYNC interval (s) against the period (s): whether the drive is synchronised after
  // it, given whether it was.
  bool take(double interval, double period, bool synchronised);

  int size() const { return n_; }  // the intervals held, up to kSize
  bool full() const { return n_ == kSize; }
  double median() const;  // s, the upper median of the intervals held; NaN without any
  void clear();

 private:
  double interval_[kSize] = {};  // s, a ring: next_ is where the next goes (the oldest once full)
  bool on_time_[kSize] = {};
  int n_ = 0, next_ = 0, on_time_count_ = 0;
};

}  // namespace usrt
