// SmoothProfile: a C2 scalar schedule y(x) built from holds and quintic
// smoothstep ramps, with exact first/second derivatives and exact integral.
//
// Used by the simulator for speed v(t), heading rate per metre κ(s) and climb
// angle γ(s). Between two knots (x_i, y_i), (x_{i+1}, y_{i+1}) the value is
//   y(x) = y_i + Δy · S(u),  u = (x - x_i) / L,  S(u) = 10u³ - 15u⁴ + 6u⁵,
// the quintic smoothstep (S, S', S'' continuous with S'(0)=S'(1)=S''(0)=S''(1)=0),
// so the schedule is C2 everywhere, including at the knots. Closed forms:
//   S'(u)  = 30u²(1-u)²,  S''(u) = 60u(1-u)(1-2u),  ∫₀ᵘ S = 2.5u⁴ - 3u⁵ + u⁶.
// Outside [0, end()] the first/last value is held (or the schedule repeats,
// see makePeriodic()).
#pragma once

#include <vector>

namespace rtfgo::sim {

class SmoothProfile {
 public:
  struct Sample {
    double y = 0.0;      // value
    double dy = 0.0;     // dy/dx
    double ddy = 0.0;    // d²y/dx²
    double int_y = 0.0;  // ∫₀ˣ y dx'
  };

  explicit SmoothProfile(double y0 = 0.0);

  // Builders append segments at end(); lengths must be > 0 (assert).
  SmoothProfile& hold(double dx);               // keep the current value for dx
  SmoothProfile& holdUntil(double x);           // hold up to x; no-op if x <= end()
  SmoothProfile& ramp(double dx, double y_to);  // smoothstep to y_to over dx

  // Repeat the schedule with period end(); needs last value == first value.
  void makePeriodic();

  double end() const { return xs_.back(); }
  double lastValue() const { return ys_.back(); }
  bool periodic() const { return period_ > 0.0; }

  Sample at(double x) const;
  double value(double x) const { return at(x).y; }
  double derivative(double x) const { return at(x).dy; }
  double integral(double x) const { return at(x).int_y; }

 private:
  void push(double x, double y);

  std::vector<double> xs_;   // knots, strictly increasing, xs_[0] = 0
  std::vector<double> ys_;   // values at the knots
  std::vector<double> cum_;  // ∫₀^{x_i} y
  double period_ = 0.0;      // 0: not periodic
};

}  // namespace rtfgo::sim
