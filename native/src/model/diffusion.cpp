#include "flowmotion/model/diffusion.hpp"

#include <cmath>
#include <stdexcept>

namespace flowmotion::diffusion {
namespace {

constexpr double kHalfPi = 1.57079632679489661923;

// f(u) = cos^2((u + s) / (1 + s) * pi / 2), the cosine schedule's abar before normalisation by f(0).
double cosine_signal(double u) {
  const double c = std::cos((u + kCosineOffset) / (1.0 + kCosineOffset) * kHalfPi);
  return c * c;
}

void require_same_shape(const torch::Tensor& a, const torch::Tensor& b, const char* what) {
  if (a.sizes() != b.sizes()) throw std::invalid_argument(std::string(what) + ": shapes differ");
}

}  // namespace

Schedule Schedule::cosine(int steps) {
  if (steps < 1) throw std::invalid_argument("diffusion steps must be at least 1, got " + std::to_string(steps));
  std::vector<double> betas(static_cast<size_t>(steps));
  for (int t = 1; t <= steps; ++t)
    betas[static_cast<size_t>(t - 1)] =
        std::min(1.0 - cosine_signal(double(t) / steps) / cosine_signal(double(t - 1) / steps), kMaxBeta);
  return from_betas(betas);
}

Schedule Schedule::from_betas(const std::vector<double>& betas) {
  if (betas.empty()) throw std::invalid_argument("a diffusion schedule needs at least one beta");
  Schedule schedule;
  schedule.beta_ = {0.0};
  schedule.alpha_bar_ = {1.0};
  for (size_t i = 0; i < betas.size(); ++i) {
    if (!(betas[i] > 0 && betas[i] < 1))
      throw std::invalid_argument("beta_" + std::to_string(i + 1) + " must be in (0, 1), got " + std::to_string(betas[i]));
    schedule.beta_.push_back(betas[i]);
    schedule.alpha_bar_.push_back(schedule.alpha_bar_.back() * (1.0 - betas[i]));
  }
  return schedule;
}

void Schedule::require_step(int t, int first) const {
  if (t < first || t > steps())
    throw std::invalid_argument("diffusion step must be in " + std::to_string(first) + " .. " + std::to_string(steps()) +
                                ", got " + std::to_string(t));
}

double Schedule::beta(int t) const {
  require_step(t, 1);
  return beta_[static_cast<size_t>(t)];
}

double Schedule::alpha_bar(int t) const {
  require_step(t, 0);
  return alpha_bar_[static_cast<size_t>(t)];
}

double Schedule::posterior_variance(int t) const {
  require_step(t, 1);
  return (1.0 - alpha_bar(t - 1)) * beta(t) / (1.0 - alpha_bar(t));
}

Schedule::MeanCoefficients Schedule::posterior_mean_coefficients(int t) const {
  require_step(t, 1);
  const double remaining = 1.0 - alpha_bar(t);
  return {std::sqrt(alpha_bar(t - 1)) * beta(t) / remaining, std::sqrt(1.0 - beta(t)) * (1.0 - alpha_bar(t - 1)) / remaining};
}

torch::Tensor q_sample(const Schedule& schedule, const torch::Tensor& x1, const torch::Tensor& t, const torch::Tensor& noise) {
  require_same_shape(x1, noise, "q_sample(x1, noise)");
  if (t.dim() != 1 || t.size(0) != x1.size(0))
    throw std::invalid_argument("q_sample: steps must have shape [B] matching the batch of " + std::to_string(x1.size(0)));
  const torch::Tensor steps = t.to(torch::kLong);
  if (steps.numel() > 0 && (steps.min().item<int64_t>() < 1 || steps.max().item<int64_t>() > schedule.steps()))
    throw std::invalid_argument("q_sample: steps must be in 1 .. " + std::to_string(schedule.steps()));
  // 1 - abar in double precision: in float32 it would keep only a few digits at small t.
  const torch::Tensor abar = torch::tensor(schedule.alpha_bars(), torch::kFloat64).index_select(0, steps).view({-1, 1, 1});
  return abar.sqrt().to(x1.dtype()) * x1 + (1.0 - abar).sqrt().to(x1.dtype()) * noise;
}

torch::Tensor posterior_mean(const Schedule& schedule, const torch::Tensor& x1, const torch::Tensor& x_t, int t) {
  require_same_shape(x1, x_t, "posterior_mean(x1, x_t)");
  const auto c = schedule.posterior_mean_coefficients(t);
  return c.clean * x1 + c.noisy * x_t;
}

torch::Tensor ddim_step(const Schedule& schedule, const torch::Tensor& prediction, const torch::Tensor& x_t, int t, int r) {
  require_same_shape(prediction, x_t, "ddim_step(prediction, x_t)");
  if (!(r >= 0 && r < t)) throw std::invalid_argument("ddim_step goes from step t to an earlier step r >= 0");
  const double abar_t = schedule.alpha_bar(t), abar_r = schedule.alpha_bar(r);
  const torch::Tensor noise = (x_t - std::sqrt(abar_t) * prediction) / std::sqrt(1.0 - abar_t);
  return std::sqrt(abar_r) * prediction + std::sqrt(1.0 - abar_r) * noise;
}

std::vector<int> ddim_timesteps(int total_steps, int steps) {
  if (steps < 1 || steps > total_steps)
    throw std::invalid_argument("DDIM steps must be between 1 and the schedule's " + std::to_string(total_steps) + ", got " +
                                std::to_string(steps));
  std::vector<int> out;
  // round(i T / K) in integers; strictly decreasing because T / K >= 1.
  for (int i = steps; i >= 0; --i) out.push_back(static_cast<int>((2LL * i * total_steps + steps) / (2LL * steps)));
  return out;
}

flow::TrainingExample training_example(const Schedule& schedule, const torch::Tensor& x1) {
  const torch::Tensor noise = torch::randn_like(x1);
  const torch::Tensor t = torch::randint(1, schedule.steps() + 1, {x1.size(0)}, torch::kLong);
  return {q_sample(schedule, x1, t, noise), t.to(torch::kFloat32) / static_cast<double>(schedule.steps()), x1};
}

Solver parse_solver(const std::string& name) {
  if (name == "ddpm") return Solver::ddpm;
  if (name == "ddim") return Solver::ddim;
  throw std::invalid_argument("diffusion solver must be ddpm or ddim; got '" + name + "'");
}

torch::Tensor sample_ddpm(const Schedule& schedule, const CleanPredictor& predict, const torch::Tensor& start,
                          const NoiseSource& noise, const flow::StepCallback& after_step) {
  const int T = schedule.steps();
  torch::Tensor x = start;
  for (int t = T; t >= 1; --t) {
    x = posterior_mean(schedule, predict(x, t), x, t);
    if (t > 1) x = x + std::sqrt(schedule.posterior_variance(t)) * noise();
    if (after_step && !after_step(T - t + 1, T)) throw flow::Cancelled();
  }
  return x;
}

torch::Tensor sample_ddim(const Schedule& schedule, const CleanPredictor& predict, const torch::Tensor& start, int steps,
                          const flow::StepCallback& after_step) {
  const std::vector<int> grid = ddim_timesteps(schedule.steps(), steps);
  torch::Tensor x = start;
  for (size_t i = 0; i + 1 < grid.size(); ++i) {
    x = ddim_step(schedule, predict(x, grid[i]), x, grid[i], grid[i + 1]);
    if (after_step && !after_step(static_cast<int>(i) + 1, steps)) throw flow::Cancelled();
  }
  return x;
}

}  // namespace flowmotion::diffusion
