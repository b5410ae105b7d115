// The correlation fit recovers alpha and xi0 from synthetic grains built with known values.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "triax/analysis/Correlation.hpp"

using namespace triax::analysis;

TEST_CASE("The data-collapse fit recovers alpha and xi0 of synthetic data", "[analysis][correlation]") {
  // S log-uniform over three decades; X = C (S / S_av)^(1 / alpha) times a noise of mean 1, so
  // that xi = ln(X_bin / X_av) = eta / alpha + ln(C / X_av): the fit must give alpha and that xi0.
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> exponent(-4.0, -1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  const double alpha[3] = {27.0, -9.0, 1.0}, scale[3] = {0.7, 5.0, 3.0};
  std::vector<double> S(200000);
  for (double& s : S) s = std::pow(10.0, exponent(random));
  double s_av = 0.0;
  for (const double s : S) s_av += s;
  s_av /= static_cast<double>(S.size());
  std::vector<GrainSample> grains;
  for (const double s : S) {
    double x[3];
    for (int q = 0; q < 3; ++q) x[q] = scale[q] * std::pow(s / s_av, 1.0 / alpha[q]) * (1.0 + noise(random));
    grains.push_back({s, x[0], x[1], x[2]});
  }
  const Correlation c = correlate(grains, {.bins_per_decade = 10, .min_count = 20, .weighted = true});
  CHECK(c.grains == grains.size());
  CHECK(c.S_av == Approx(s_av).epsilon(1e-12));
  CHECK(c.bins.size() >= 29);
  for (int q = 0; q < 3; ++q) {
    const double xi0 = std::log(scale[q] / c.X_av[q]);
    INFO(kQuantityName[q] << ": alpha " << c.fit[q].alpha << " (" << alpha[q] << "), xi0 " << c.fit[q].xi0 << " (" << xi0 << ")");
    CHECK(c.fit[q].alpha == Approx(alpha[q]).epsilon(0.02));
    CHECK(c.fit[q].xi0 == Approx(xi0).margin(2e-3));
    CHECK(c.fit[q].residual < 0.05 * std::abs(alpha[q]));
  }
  // A quantity with no trend has |alpha| far larger than any of these.
  for (auto& g : grains) g.R = 2.0 * (1.0 + noise(random));
  CHECK(std::abs(correlate(grains).fit[2].alpha) > 100.0);
}

TEST_CASE("The unweighted fit and its bootstrap intervals", "[analysis][correlation]") {
  // The same synthetic grains, fewer and noisier: every bin alike recovers alpha too, and the 95 %
  // intervals of the resampled fits hold the true alpha and shrink as the grains grow in number.
  auto synthetic = [](std::size_t n, std::uint64_t seed) {
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> exponent(-4.0, -1.0);
    std::normal_distribution<double> noise(0.0, 0.05);
    std::vector<GrainSample> grains;
    for (std::size_t k = 0; k < n; ++k) {
      const double s = std::pow(10.0, exponent(random));
      grains.push_back({s, 0.7 * std::pow(s, 1.0 / 27.0) * (1.0 + noise(random)),
                        5.0 * std::pow(s, -1.0 / 9.0) * (1.0 + noise(random)), 3.0 * s * (1.0 + noise(random))});
    }
    return grains;
  };
  const double alpha[3] = {27.0, -9.0, 1.0};
  double width[2][3];
  for (const std::size_t n : {20000, 80000}) {
    const Correlation c = correlate(synthetic(n, 5), {.resamples = 200, .seed = 3});
    for (int q = 0; q < 3; ++q) {
      INFO(kQuantityName[q] << " with " << n << " grains: alpha " << c.fit[q].alpha << " in [" << c.interval[q].alpha_low
                            << ", " << c.interval[q].alpha_high << "]");
      CHECK(c.fit[q].alpha == Approx(alpha[q]).epsilon(0.1));
      CHECK(c.interval[q].alpha_low < alpha[q]);
      CHECK(c.interval[q].alpha_high > alpha[q]);
      CHECK(c.interval[q].residual_low <= c.fit[q].residual * 1.5);
      width[n == 80000][q] = c.interval[q].alpha_high - c.interval[q].alpha_low;
    }
  }
  for (int q = 0; q < 3; ++q) CHECK(width[1][q] < 0.75 * width[0][q]);  // 1/sqrt(4) = 0.5 expected
  // The same seed gives the same intervals.
  const Correlation a = correlate(synthetic(5000, 1), {.resamples = 50, .seed = 9});
  const Correlation b = correlate(synthetic(5000, 1), {.resamples = 50, .seed = 9});
  CHECK(a.interval[0].alpha_low == b.interval[0].alpha_low);
}

TEST_CASE("The band's bins alone: the fit over eta > 0 recovers the band's own alpha", "[analysis][correlation]") {
  // X follows one power of S outside the band (S below S_av: eta < 0) and another in it; the fit
  // over every bin mixes the two, the band's bins alone give the band's.
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> exponent(-4.0, -1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<double> S(200000);
  for (double& s : S) s = std::pow(10.0, exponent(random));
  double s_av = 0.0;
  for (const double s : S) s_av += s;
  s_av /= static_cast<double>(S.size());
  const double outside = 40.0, band = 10.0;  // alpha of the void ratio on either side
  std::vector<GrainSample> grains;
  for (const double s : S) {
    const double nu = 0.7 * std::pow(s / s_av, 1.0 / (s < s_av ? outside : band)) * (1.0 + noise(random));
    grains.push_back({s, nu, 4.0 * (1.0 + noise(random)), 1.0 + noise(random)});
  }
  const Correlation all = correlate(grains, {.weighted = true});
  const Correlation in_band = correlate(grains, {.weighted = true, .band_only = true});
  INFO("alpha over every bin " << all.fit[0].alpha << ", over the band's " << in_band.fit[0].alpha);
  CHECK(in_band.fit[0].alpha == Approx(band).epsilon(0.05));
  CHECK(std::abs(all.fit[0].alpha - band) > 0.2 * band);
  CHECK(in_band.bins.size() == all.bins.size());  // the bins are listed alike; the fit takes the band's
}
