#include "triax/scenarios/VolumeServo.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace triax {

VolumeServo::State VolumeServo::next(const State& now, double volumetric_strain) const {
  const double integral = now.integral + interval * volumetric_strain;
  return {now.pressure - gain * interval * (volumetric_strain + second_rate * integral), integral};
}

PressureStepAnswer pressureStepAnswer(std::span<const double> times, std::span<const double> strains, double delta,
                                      double interval) {
  const std::size_t n = strains.size(), first = n - n / 4;
  if (n < 8 || times.size() != n) throw std::runtime_error("a pressure step's answer needs at least 8 readings");
  double final = 0.0;
  for (std::size_t k = first; k < n; ++k) final += strains[k];
  final /= static_cast<double>(n - first);
  if (!(final > 0.0))
    throw std::runtime_error("the sample did not compact under a pressure step of " + std::to_string(delta) +
                             " Pa (volumetric strain " + std::to_string(final) + "): no volume servo can be set");
  const double p_inf = final / delta, age = 1.5 * interval;  // [1/Pa], [s]
  // P(i w) e^{-i w age} by the trapezoid rule over (0, 0), (t_k, p_k).
  const auto response = [&](double w) {
    std::complex<double> integral = 0.0;
    double t0 = 0.0, f0 = -p_inf;
    for (std::size_t k = 0; k < n; ++k) {
      const double t1 = times[k], f1 = strains[k] / delta - p_inf;
      integral += 0.5 * (t1 - t0) * (f0 * std::polar(1.0, -w * t0) + f1 * std::polar(1.0, -w * t1));
      t0 = t1, f0 = f1;
    }
    return (p_inf + std::complex<double>(0.0, w) * integral) * std::polar(1.0, -w * age);
  };
  // The first w, up a log grid from one cycle over the record to the readings' Nyquist rate,
  // where the lag reaches 90 degrees (the integrator adds the other 90).
  const double w_low = 2.0 * std::numbers::pi / times.back(), w_high = std::numbers::pi / interval;
  constexpr int kPoints = 400;
  double w180 = w_high;
  for (int k = 0; k <= kPoints; ++k) {
    const double w = w_low * std::pow(w_high / w_low, static_cast<double>(k) / kPoints);
    const std::complex<double> p = response(w);
    if (p.imag() < 0.0 && p.real() <= 0.0) {  // phase in [-180, -90] degrees
      w180 = w;
      break;
    }
  }
  return {1.0 / p_inf, w180, w180 / (VolumeServo::kGainMargin * std::abs(response(w180)))};
}

double VolumeServo::pressure(const State& state, std::int64_t reading) const {
  if (feedforward.empty()) return std::max(0.0, state.pressure);
  const auto k = static_cast<std::size_t>(std::min<std::int64_t>(reading, std::ssize(feedforward) - 1));
  return std::max(0.0, state.pressure + feedforward[k]);
}

// The plant's lag at w180 (90 degrees there) as a time: pi / (2 w180).
double feedforwardLead(const PressureStepAnswer& answer) { return 0.5 * std::numbers::pi / answer.crossover; }

std::vector<double> feedforwardOf(const PressureStepAnswer& answer, double interval, std::span<const double> start_compaction) {
  std::vector<double> feedforward;
  const auto lead = static_cast<std::size_t>(std::llround(feedforwardLead(answer) / interval));  // [readings]
  for (std::size_t k = lead; k < start_compaction.size(); ++k) feedforward.push_back(-answer.modulus * start_compaction[k]);
  return feedforward;
}

VolumeServo volumeServoFor(const PressureStepAnswer& answer, double interval, std::vector<double> feedforward) {
  return {answer.gain, 0.1 * answer.gain / answer.modulus, interval, std::move(feedforward)};
}

double startCompactionTime(const PressureStepAnswer& answer) {
  return 2.0 * answer.modulus / answer.gain + feedforwardLead(answer);
}

}  // namespace triax
