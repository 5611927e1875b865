#include "usrt/sync_window.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace usrt {

bool SyncWindow::take(double interval, double period, bool synchronised) {
  const double tolerance = kTolerance * period;
  const bool on_time = -tolerance <= interval - period && interval - period <= tolerance;
  if (n_ == kSize) on_time_count_ -= on_time_[next_];
  interval_[next_] = interval;
  on_time_[next_] = on_time;
  next_ = (next_ + 1) % kSize;
  if (n_ < kSize) ++n_;
  on_time_count_ += on_time;
  if (synchronised) {
    if (on_time_count_ > 0 || n_ < kSize) return true;
    double sum = 0.0;  // oldest first
    for (int i = 0; i < kSize; ++i) sum += interval_[(next_ + i) % kSize];
    return std::abs(sum / kSize - period) <= tolerance;
  }
  return on_time_count_ > kSize / 2 || (n_ == kSize && std::abs(median() - period) <= tolerance);
}

double SyncWindow::median() const {
  if (n_ == 0) return std::numeric_limits<double>::quiet_NaN();
  double sorted[kSize];
  std::copy(interval_, interval_ + n_, sorted);  // the order held does not matter to a median
  std::sort(sorted, sorted + n_);
  return sorted[n_ / 2];
}

void SyncWindow::clear() { n_ = next_ = on_time_count_ = 0; }

}  // namespace usrt
