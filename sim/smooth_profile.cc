#include "sim/smooth_profile.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace rtfgo::sim {

namespace {
// Quintic smoothstep and its derivatives / integral (header comment).
double smoothstep(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }
double smoothstepD1(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }
double smoothstepD2(double u) { return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u); }
double smoothstepInt(double u) { return u * u * u * u * (2.5 + u * (-3.0 + u)); }
}  // namespace

SmoothProfile::SmoothProfile(double y0) : xs_{0.0}, ys_{y0}, cum_{0.0} {}

void SmoothProfile::push(double x, double y) {
  assert(x > xs_.back());
  assert(period_ == 0.0 && "profile is closed by makePeriodic()");
  const double L = x - xs_.back();
  // Segment integral: y_i L + Δy L ∫₀¹ S = L (y_i + y_{i+1}) / 2.
  cum_.push_back(cum_.back() + 0.5 * L * (ys_.back() + y));
  xs_.push_back(x);
  ys_.push_back(y);
}

SmoothProfile& SmoothProfile::hold(double dx) {
  assert(dx > 0.0);
  push(end() + dx, lastValue());
  return *this;
}

SmoothProfile& SmoothProfile::holdUntil(double x) {
  if (x > end()) push(x, lastValue());
  return *this;
}

SmoothProfile& SmoothProfile::ramp(double dx, double y_to) {
  assert(dx > 0.0);
  push(end() + dx, y_to);
  return *this;
}

void SmoothProfile::makePeriodic() {
  assert(end() > 0.0);
  assert(std::abs(lastValue() - ys_.front()) < 1e-12);
  period_ = end();
}

SmoothProfile::Sample SmoothProfile::at(double x) const {
  Sample out;
  double offset_int = 0.0;  // integral over whole periods before x
  if (period_ > 0.0) {
    const double n = std::floor(x / period_);
    x -= n * period_;
    offset_int = n * cum_.back();
    x = std::clamp(x, 0.0, period_);
  }
  if (x <= 0.0) {  // hold the first value (x < 0 only if not periodic)
    out.y = ys_.front();
    out.int_y = offset_int + ys_.front() * x;
    return out;
  }
  if (x >= end()) {  // hold the last value
    out.y = ys_.back();
    out.int_y = offset_int + cum_.back() + ys_.back() * (x - end());
    return out;
  }
  const auto it = std::upper_bound(xs_.begin(), xs_.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - xs_.begin()) - 1;  // xs_[i] <= x < xs_[i+1]
  const double L = xs_[i + 1] - xs_[i];
  const double u = (x - xs_[i]) / L;
  const double dy = ys_[i + 1] - ys_[i];
  out.y = ys_[i] + dy * smoothstep(u);
  out.dy = dy * smoothstepD1(u) / L;
  out.ddy = dy * smoothstepD2(u) / (L * L);
  out.int_y = offset_int + cum_[i] + ys_[i] * (x - xs_[i]) + dy * L * smoothstepInt(u);
  return out;
}

}  // namespace rtfgo::sim
