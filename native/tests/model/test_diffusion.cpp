// The diffusion baseline's maths: cosine schedule, forward process, posterior, DDPM and DDIM sampling,
// checked against closed forms and hand-computed values, with fake networks where a network is needed.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/model/diffusion.hpp"

namespace df = flowmotion::diffusion;
using flowmotion::kPi;

namespace {

// The cosine schedule's closed form, written out again: abar(t) = f(t/T) / f(0).
double closed_form_alpha_bar(int t, int T) {
  auto f = [](double u) { return std::pow(std::cos((u + 0.008) / 1.008 * kPi / 2), 2); };
  return f(double(t) / T) / f(0.0);
}

double max_abs(const torch::Tensor& t) { return t.abs().max().item<double>(); }

}  // namespace

TEST(DiffusionSchedule, CosineScheduleMatchesItsClosedForm) {
  const df::Schedule s = df::Schedule::cosine();
  ASSERT_EQ(s.steps(), 1000);
  EXPECT_EQ(s.alpha_bar(0), 1.0);
  EXPECT_GT(s.alpha_bar(1), 0.9999);
  EXPECT_LT(s.alpha_bar(1000), 1e-8);
  for (int t = 1; t <= 1000; ++t) {
    EXPECT_LT(s.alpha_bar(t), s.alpha_bar(t - 1)) << t;
    EXPECT_LE(s.beta(t), 0.999) << t;
  }
  // The product of (1 - beta) telescopes to the closed form everywhere the clip does not act.
  for (int t = 0; t < 1000; ++t) EXPECT_NEAR(s.alpha_bar(t), closed_form_alpha_bar(t, 1000), 1e-9) << t;
  // f(1) = cos^2(pi / 2) = 0, so 1 - f(1) / f(0.999) = 1 is clipped to 0.999.
  EXPECT_DOUBLE_EQ(s.beta(1000), 0.999);
  // Hand-computed: cos(0.508 / 1.008 * pi / 2)^2 = 0.49377, cos(0.008 / 1.008 * pi / 2)^2 = 0.99984.
  EXPECT_NEAR(s.alpha_bar(500), 0.493844, 1e-5);
  EXPECT_NEAR(s.alpha_bar(250), 0.847012, 1e-5);
  // Near the end f(u) ~ ((1 - u) / 1.008 * pi / 2)^2: f(0.999) = 2.4284e-6.
  EXPECT_NEAR(s.alpha_bar(999) / 2.42877e-6, 1.0, 1e-4);
  EXPECT_NEAR(s.network_time(1000), 1.0, 0);
  EXPECT_NEAR(s.network_time(250), 0.25, 0);
  EXPECT_THROW(df::Schedule::cosine(0), std::invalid_argument);
  EXPECT_THROW(s.alpha_bar(1001), std::invalid_argument);
  EXPECT_THROW(s.beta(0), std::invalid_argument);
}

TEST(DiffusionSchedule, PosteriorAtHandComputedPoints) {
  // beta = 0.1, 0.2: abar_1 = 0.9, abar_2 = 0.72.
  const df::Schedule s = df::Schedule::from_betas({0.1, 0.2});
  EXPECT_NEAR(s.alpha_bar(2), 0.72, 1e-15);
  // beta_tilde_2 = 0.1 * 0.2 / 0.28; c1 = sqrt(0.9) 0.2 / 0.28; c2 = sqrt(0.8) 0.1 / 0.28.
  EXPECT_NEAR(s.posterior_variance(2), 0.0714285714, 1e-9);
  EXPECT_NEAR(s.posterior_mean_coefficients(2).clean, 0.6776309271, 1e-9);
  EXPECT_NEAR(s.posterior_mean_coefficients(2).noisy, 0.3194382825, 1e-9);
  // At t = 1 the posterior is the clean motion itself.
  EXPECT_EQ(s.posterior_variance(1), 0.0);
  EXPECT_NEAR(s.posterior_mean_coefficients(1).clean, 1.0, 1e-15);
  EXPECT_EQ(s.posterior_mean_coefficients(1).noisy, 0.0);
  const torch::Tensor x1 = torch::full({1, 2, 3}, 2.0), xt = torch::full({1, 2, 3}, -1.0);
  EXPECT_NEAR(df::posterior_mean(s, x1, xt, 2)[0][1][2].item<double>(), 2 * 0.6776309271 - 0.3194382825, 1e-6);
  EXPECT_THROW(df::Schedule::from_betas({0.1, 1.0}), std::invalid_argument);
  EXPECT_THROW(df::Schedule::from_betas({}), std::invalid_argument);
}

TEST(DiffusionSchedule, PosteriorIsTheGaussianConditionalOfTheForwardProcess) {
  // Given x1, x_{t-1} ~ N(sqrt(abar_{t-1}) x1, v) with v = 1 - abar_{t-1}, and x_t = sqrt(alpha_t) x_{t-1} +
  // sqrt(beta_t) z. Conditioning the joint Gaussian on x_t: mean m + k (x_t - sqrt(abar_t) x1),
  // variance v - k sqrt(alpha_t) v, with k = sqrt(alpha_t) v / (alpha_t v + beta_t).
  const df::Schedule s = df::Schedule::cosine();
  for (int t : {2, 3, 10, 300, 500, 999, 1000}) {
    const double beta = s.beta(t), alpha = 1 - beta, v = 1 - s.alpha_bar(t - 1);
    const double k = std::sqrt(alpha) * v / (alpha * v + beta);
    const double x1 = 0.7, xt = -1.3;
    const double mean = std::sqrt(s.alpha_bar(t - 1)) * x1 + k * (xt - std::sqrt(s.alpha_bar(t)) * x1);
    const auto c = s.posterior_mean_coefficients(t);
    EXPECT_NEAR(c.clean * x1 + c.noisy * xt, mean, 1e-9) << t;
    EXPECT_NEAR(s.posterior_variance(t), v - k * std::sqrt(alpha) * v, 1e-9) << t;
  }
}

TEST(DiffusionForward, QSampleHasTheForwardMarginal) {
  const df::Schedule s = df::Schedule::cosine();
  torch::manual_seed(3);
  const int64_t n = 40000;
  const torch::Tensor x1 = torch::full({3, 200, 200}, 0.7);
  const torch::Tensor t = torch::tensor({1, 500, 1000}, torch::kLong);
  const torch::Tensor xt = df::q_sample(s, x1, t, torch::randn_like(x1)).reshape({3, n});
  for (int i = 0; i < 3; ++i) {
    const double abar = s.alpha_bar(int(t[i].item<int64_t>()));
    const double variance = 1 - abar;
    // Sample mean within 5 standard errors, sample variance within 5 of its standard errors.
    EXPECT_NEAR(xt[i].mean().item<double>(), std::sqrt(abar) * 0.7, 5 * std::sqrt(variance / n)) << i;
    EXPECT_NEAR(xt[i].var().item<double>(), variance, 5 * variance * std::sqrt(2.0 / n)) << i;
  }
  // Exactly the two parts when one of them is zero.
  const torch::Tensor noise = torch::randn({3, 4, 5});
  const torch::Tensor zeros = torch::zeros({3, 4, 5});
  EXPECT_LT(max_abs(df::q_sample(s, zeros, t, noise)[1] - std::sqrt(1 - s.alpha_bar(500)) * noise[1]), 1e-6);
  EXPECT_LT(max_abs(df::q_sample(s, noise, t, zeros)[1] - std::sqrt(s.alpha_bar(500)) * noise[1]), 1e-6);
  EXPECT_THROW(df::q_sample(s, zeros, torch::tensor({0, 1, 2}, torch::kLong), noise), std::invalid_argument);
  EXPECT_THROW(df::q_sample(s, zeros, torch::tensor({1, 2}, torch::kLong), noise), std::invalid_argument);
}

TEST(DiffusionForward, TrainingExampleRegressesTheCleanMotionAtAUniformStep) {
  const df::Schedule s = df::Schedule::cosine();
  torch::manual_seed(1);
  const int64_t B = 512;
  const torch::Tensor x1 = torch::randn({B, 10, 10});
  const auto example = df::training_example(s, x1);
  EXPECT_TRUE(torch::equal(example.target, x1));
  ASSERT_EQ(example.time.sizes(), (std::vector<int64_t>{B}));
  double step_sum = 0;
  std::vector<torch::Tensor> noises;
  for (int64_t i = 0; i < B; ++i) {
    const double steps = example.time[i].item<double>() * 1000;
    const int t = int(std::lround(steps));
    ASSERT_NEAR(steps, t, 1e-3) << "the time is a step over T";
    ASSERT_TRUE(t >= 1 && t <= 1000) << t;
    step_sum += t;
    noises.push_back((example.x_t[i] - std::sqrt(s.alpha_bar(t)) * x1[i]) / std::sqrt(1 - s.alpha_bar(t)));
  }
  // t ~ U{1 .. 1000}: mean 500.5, standard deviation 288.7.
  EXPECT_NEAR(step_sum / B, 500.5, 5 * 288.7 / std::sqrt(double(B)));
  // What x_t holds beyond sqrt(abar_t) x1 is standard normal noise scaled by sqrt(1 - abar_t).
  const torch::Tensor noise = torch::stack(noises);
  const double n = double(noise.numel());
  EXPECT_NEAR(noise.mean().item<double>(), 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(noise.var().item<double>(), 1.0, 5 * std::sqrt(2 / n));
}

TEST(DiffusionSampling, DdimTimestepsAreEvenlySpaced) {
  const std::vector<int> fifty = df::ddim_timesteps(1000, 50);
  ASSERT_EQ(fifty.size(), 51u);
  for (size_t i = 0; i < fifty.size(); ++i) EXPECT_EQ(fifty[i], 1000 - 20 * int(i));
  EXPECT_EQ(df::ddim_timesteps(10, 3), (std::vector<int>{10, 7, 3, 0}));  // round(10 i / 3)
  EXPECT_EQ(df::ddim_timesteps(1000, 1), (std::vector<int>{1000, 0}));
  EXPECT_EQ(df::ddim_timesteps(1000, 1000).size(), 1001u);
  EXPECT_THROW(df::ddim_timesteps(1000, 0), std::invalid_argument);
  EXPECT_THROW(df::ddim_timesteps(1000, 1001), std::invalid_argument);
}

TEST(DiffusionSampling, DdimWithAPerfectPredictorFollowsTheDeterministicPathToX1) {
  const df::Schedule s = df::Schedule::cosine();
  torch::manual_seed(7);
  const torch::Tensor x1 = torch::randn({2, 8, 5}, torch::kFloat64);
  const torch::Tensor start = torch::randn({2, 8, 5}, torch::kFloat64);
  // DDIM with eta 0 keeps the noise direction of x_T: x_t = sqrt(abar_t) x1 + sqrt(1 - abar_t) eps.
  const torch::Tensor eps = (start - std::sqrt(s.alpha_bar(1000)) * x1) / std::sqrt(1 - s.alpha_bar(1000));
  for (int steps : {1, 7, 50, 1000}) {
    double worst = 0;
    int calls = 0, reported = 0;
    const df::CleanPredictor perfect = [&](const torch::Tensor& x, int t) {
      ++calls;
      worst = std::max(worst, max_abs(x - (std::sqrt(s.alpha_bar(t)) * x1 + std::sqrt(1 - s.alpha_bar(t)) * eps)));
      return x1;
    };
    const torch::Tensor end = df::sample_ddim(s, perfect, start, steps, [&](int done, int total) {
      EXPECT_EQ(total, steps);
      reported = done;
      return true;
    });
    EXPECT_LT(max_abs(end - x1), 1e-12) << steps;
    EXPECT_LT(worst, 1e-9) << steps;
    EXPECT_EQ(calls, steps);
    EXPECT_EQ(reported, steps);
  }
  const df::CleanPredictor identity = [](const torch::Tensor& x, int) { return x; };
  EXPECT_THROW(df::sample_ddim(s, identity, start, 5, [](int, int) { return false; }), flowmotion::flow::Cancelled);
}

TEST(DiffusionSampling, DdpmWithAPerfectPredictorHasTheForwardMarginalsAndEndsAtX1) {
  // With the true x1 predicted, every ancestral step samples the exact posterior, so starting from
  // q(x_T | x1), x_t is distributed as q(x_t | x1) = N(sqrt(abar_t) x1, 1 - abar_t) all the way down.
  const df::Schedule s = df::Schedule::cosine(20);
  torch::manual_seed(11);
  const int64_t n = 200000;
  const torch::Tensor x1 = torch::full({n, 1, 1}, 0.5, torch::kFloat64);
  std::map<int, std::pair<double, double>> moments;  // t -> mean, variance of x_t
  const df::CleanPredictor perfect = [&](const torch::Tensor& x, int t) {
    moments[t] = {x.mean().item<double>(), x.var().item<double>()};
    return x1;
  };
  const df::NoiseSource noise = [&] { return torch::randn({n, 1, 1}, torch::kFloat64); };
  int reported = 0;
  const torch::Tensor start = df::q_sample(s, x1, torch::full({n}, 20, torch::kLong), noise());
  const torch::Tensor end = df::sample_ddpm(s, perfect, start, noise, [&](int done, int total) {
    EXPECT_EQ(total, 20);
    reported = done;
    return true;
  });
  EXPECT_EQ(reported, 20);
  ASSERT_EQ(moments.size(), 20u);
  for (const auto& [t, m] : moments) {
    const double variance = 1 - s.alpha_bar(t);
    EXPECT_NEAR(m.first, std::sqrt(s.alpha_bar(t)) * 0.5, 5 * std::sqrt(variance / n)) << t;
    EXPECT_NEAR(m.second, variance, 5 * variance * std::sqrt(2.0 / n)) << t;
  }
  // The final variance beta_tilde_1 is 0: the last step lands on x1.
  EXPECT_LT(max_abs(end - x1), 1e-9);

  // The same with the full 1000-step schedule, from any start.
  const df::Schedule full = df::Schedule::cosine();
  const torch::Tensor small = torch::randn({2, 3, 4}, torch::kFloat64);
  const df::CleanPredictor small_perfect = [&](const torch::Tensor&, int) { return small; };
  const torch::Tensor landed = df::sample_ddpm(full, small_perfect, 3 * torch::randn({2, 3, 4}, torch::kFloat64), [] {
    return torch::randn({2, 3, 4}, torch::kFloat64);
  });
  EXPECT_LT(max_abs(landed - small), 1e-9);
  EXPECT_THROW(df::sample_ddpm(
                   full, small_perfect, small, [&] { return small; }, [](int, int) { return false; }),
               flowmotion::flow::Cancelled);
}

TEST(DiffusionSampling, SolverNames) {
  EXPECT_EQ(df::parse_solver("ddpm"), df::Solver::ddpm);
  EXPECT_EQ(df::parse_solver("ddim"), df::Solver::ddim);
  try {
    df::parse_solver("euler");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("ddpm or ddim"), std::string::npos) << error.what();
  }
}
