// The MDM-style diffusion baseline (Tevet et al. 2023): a DDPM (Ho et al. 2020) with the cosine noise
// schedule (Nichol & Dhariwal 2021) whose network predicts the clean motion x1, sampled ancestrally
// with every training step or by DDIM (Song et al. 2021, eta = 0) with fewer steps.
//
// Notation, shared with the flow code: x1 a normalised clean motion, eps ~ N(0, I). Diffusion steps
// t = 0 .. T count noise up: t = 0 is the clean motion, t = T (almost) pure noise.
//   schedule:   f(u) = cos^2((u + s) / (1 + s) * pi / 2), s = 0.008
//               beta_t = min(1 - f(t/T) / f((t-1)/T), 0.999), alpha_t = 1 - beta_t      (t = 1 .. T)
//               abar_t = prod_{i <= t} alpha_i, abar_0 = 1   (= f(t/T) / f(0) before the clip)
//   forward:    q(x_t | x1) = N(sqrt(abar_t) x1, (1 - abar_t) I):  x_t = sqrt(abar_t) x1 + sqrt(1 - abar_t) eps
//   objective:  the network G(x_t, t, c) predicts x1; loss ||G - x1||^2 over valid frames
//   posterior:  q(x_{t-1} | x_t, x1) = N(c1_t x1 + c2_t x_t, beta_tilde_t I),
//               c1_t = sqrt(abar_{t-1}) beta_t / (1 - abar_t),  c2_t = sqrt(alpha_t) (1 - abar_{t-1}) / (1 - abar_t),
//               beta_tilde_t = (1 - abar_{t-1}) beta_t / (1 - abar_t)
//   DDPM:       x_T ~ N(0, I); for t = T .. 1: x_{t-1} = c1_t G(x_t, t) + c2_t x_t + sqrt(beta_tilde_t) z
//               (beta_tilde_1 = 0, so the last step returns the prediction itself)
//   DDIM:       on steps T = tau_K > ... > tau_1 > tau_0 = 0, from t = tau_i to r = tau_{i-1}:
//               eps_hat = (x_t - sqrt(abar_t) G) / sqrt(1 - abar_t),  x_r = sqrt(abar_r) G + sqrt(1 - abar_r) eps_hat
// Network time: the MotionTransformer takes t in [0, 1] and stretches it by 1000 for its sinusoidal
// embedding; diffusion step t is given as t / T, so with T = 1000 the embedding sees the step index
// itself, as MDM's does (MDM counts its steps from 0, ours from 1).
// Shapes: motions [B, F, D] (batch, frames, features), steps [B] int64, times [B] float.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "flowmotion/model/flow.hpp"

namespace flowmotion::diffusion {

constexpr int kTrainingSteps = 1000;     // T, as MDM
constexpr double kCosineOffset = 0.008;  // s of the cosine schedule
constexpr double kMaxBeta = 0.999;       // the clip that keeps beta_T below 1

class Schedule {
 public:
  // The cosine schedule over `steps` = T steps. Throws std::invalid_argument when steps < 1.
  static Schedule cosine(int steps = kTrainingSteps);
  // A schedule of given beta_1 .. beta_T, each in (0, 1). Throws std::invalid_argument otherwise.
  static Schedule from_betas(const std::vector<double>& betas);

  int steps() const { return static_cast<int>(beta_.size()) - 1; }      // T
  double beta(int t) const;                                             // t in 1 .. T
  double alpha_bar(int t) const;                                        // t in 0 .. T; alpha_bar(0) = 1
  const std::vector<double>& alpha_bars() const { return alpha_bar_; }  // [T + 1], index t
  double posterior_variance(int t) const;                               // beta_tilde_t, t in 1 .. T
  struct MeanCoefficients {
    double clean;  // c1_t, multiplies x1
    double noisy;  // c2_t, multiplies x_t
  };
  MeanCoefficients posterior_mean_coefficients(int t) const;                     // t in 1 .. T
  double network_time(int t) const { return static_cast<double>(t) / steps(); }  // t / T

 private:
  void require_step(int t, int first) const;
  std::vector<double> beta_, alpha_bar_;  // [T + 1] each, index t; beta_[0] = 0, alpha_bar_[0] = 1
};

// x_t = sqrt(abar_t) x1 + sqrt(1 - abar_t) noise.  x1, noise: [B, F, D]; t: [B] int64 in 1 .. T -> [B, F, D].
torch::Tensor q_sample(const Schedule& schedule, const torch::Tensor& x1, const torch::Tensor& t, const torch::Tensor& noise);

// Posterior mean c1_t x1 + c2_t x_t at one step t shared by the batch.  x1, x_t: [B, F, D] -> [B, F, D].
torch::Tensor posterior_mean(const Schedule& schedule, const torch::Tensor& x1, const torch::Tensor& x_t, int t);

// One DDIM (eta = 0) step from step t to the earlier step r (0 <= r < t) given the prediction G of x1.
// prediction, x_t: [B, F, D] -> x_r [B, F, D].
torch::Tensor ddim_step(const Schedule& schedule, const torch::Tensor& prediction, const torch::Tensor& x_t, int t, int r);

// DDIM's steps T = tau_K > ... > tau_1 > tau_0 = 0 for K = `steps`, evenly spaced: tau_i = round(i T / K).
// K + 1 values. Throws std::invalid_argument unless 1 <= steps <= T.
std::vector<int> ddim_timesteps(int total_steps, int steps);

// One training example of the diffusion objective: t ~ U{1 .. T} per sample, eps ~ N(0, I) (drawn from
// LibTorch's default generator: eps first, then t), x_t = q_sample(x1, t, eps), network time t / T, target x1.
// x1: [B, F, D].
flow::TrainingExample training_example(const Schedule& schedule, const torch::Tensor& x1);

enum class Solver { ddpm, ddim };

// "ddpm" or "ddim"; throws std::invalid_argument naming the choices otherwise.
Solver parse_solver(const std::string& name);

// The network's prediction of x1 at step t (guidance already applied).  x_t: [B, F, D] -> [B, F, D].
using CleanPredictor = std::function<torch::Tensor(const torch::Tensor& x_t, int t)>;
// Fresh N(0, I) noise of the batch's shape [B, F, D], one draw per call.
using NoiseSource = std::function<torch::Tensor()>;

// Ancestral sampling through all T steps from x_T = start: x_{t-1} = posterior_mean(G(x_t, t), x_t, t) +
// sqrt(beta_tilde_t) z, z from `noise` (not drawn at t = 1, where beta_tilde_1 = 0). `after_step(done, T)`
// runs after each step; when it returns false sampling stops and throws flow::Cancelled.
torch::Tensor sample_ddpm(const Schedule& schedule, const CleanPredictor& predict, const torch::Tensor& start,
                          const NoiseSource& noise, const flow::StepCallback& after_step = {});

// Deterministic DDIM sampling from x_T = start over ddim_timesteps(T, steps); `after_step(done, steps)`
// as for sample_ddpm.
torch::Tensor sample_ddim(const Schedule& schedule, const CleanPredictor& predict, const torch::Tensor& start, int steps,
                          const flow::StepCallback& after_step = {});

}  // namespace flowmotion::diffusion
