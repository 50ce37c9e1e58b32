#include "flowmotion/corpus/curves.hpp"
#include "flowmotion/common/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flowmotion::corpus {

namespace {}

double smootherstep(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * u * (u * (u * 6.0 - 15.0) + 10.0);
}

double smooth_bump(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  const double v = u * (1.0 - u);
  return 64.0 * v * v * v;
}

double smooth_window(double t, double start, double end, double ramp) {
  ramp = std::max(1e-6, std::min(ramp, 0.5 * (end - start)));
  return smootherstep((t - start) / ramp) * (1.0 - smootherstep((t - (end - ramp)) / ramp));
}

KeyCurve& KeyCurve::add(double time, double value) {
  if (!times_.empty() && time <= times_.back()) throw std::invalid_argument("KeyCurve::add: key times must increase strictly");
  times_.push_back(time);
  values_.push_back(value);
  return *this;
}

double KeyCurve::operator()(double t) const {
  if (times_.empty()) return 0.0;
  if (t <= times_.front()) return values_.front();
  if (t >= times_.back()) return values_.back();
  const size_t i = static_cast<size_t>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  const size_t n = times_.size();
  // Catmull-Rom velocity, zeroed at local extrema and plateaus so that the curve never overshoots
  // its keys (a foot keyed onto the floor must not dip below it).
  auto velocity = [&](size_t k) {
    if (k == 0 || k + 1 == n) return 0.0;
    const double before = values_[k] - values_[k - 1], after = values_[k + 1] - values_[k];
    if (before * after <= 0.0) return 0.0;
    const double slope = (values_[k + 1] - values_[k - 1]) / (times_[k + 1] - times_[k - 1]);
    // Twice the smaller neighbouring slope keeps a quintic segment with zero end accelerations
    // monotone between monotone keys.
    const double limit =
        2.0 * std::min(std::fabs(before) / (times_[k] - times_[k - 1]), std::fabs(after) / (times_[k + 1] - times_[k]));
    return std::copysign(std::min(std::fabs(slope), limit), slope);
  };
  const double h = times_[i + 1] - times_[i];
  const double u = (t - times_[i]) / h;
  const double p0 = values_[i], p1 = values_[i + 1];
  const double v0 = velocity(i) * h, v1 = velocity(i + 1) * h;
  // Quintic Hermite basis with zero end accelerations.
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  const double h0 = 1 - 10 * u3 + 15 * u4 - 6 * u5;
  const double h1 = u - 6 * u3 + 8 * u4 - 3 * u5;
  const double h2 = -4 * u3 + 7 * u4 - 3 * u5;
  const double h3 = 10 * u3 - 15 * u4 + 6 * u5;
  return h0 * p0 + h1 * v0 + h2 * v1 + h3 * p1;
}

SmoothNoise::SmoothNoise(std::mt19937_64& rng, double amplitude, double low_hz, double high_hz) {
  std::uniform_real_distribution<double> frequency(low_hz, high_hz), phase(0.0, 2.0 * kPi), share(0.5, 1.0);
  double total = 0.0;
  double shares[kTerms];
  for (int k = 0; k < kTerms; ++k) {
    shares[k] = share(rng);
    total += shares[k] * shares[k];
  }
  // A sinusoid of amplitude a has variance a^2 / 2; scale the sum to the requested deviation.
  const double scale = amplitude * std::sqrt(2.0 / total);
  for (int k = 0; k < kTerms; ++k) {
    amplitude_[k] = shares[k] * scale;
    omega_[k] = 2.0 * kPi * frequency(rng);
    phase_[k] = phase(rng);
  }
}

double SmoothNoise::operator()(double t) const {
  double sum = 0.0;
  for (int k = 0; k < kTerms; ++k) sum += amplitude_[k] * std::sin(omega_[k] * t + phase_[k]);
  return sum;
}

}  // namespace flowmotion::corpus
