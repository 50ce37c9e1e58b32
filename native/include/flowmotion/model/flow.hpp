// Conditional flow matching on the optimal-transport path (Lipman et al. 2023), as the FlowMotion
// paper uses it: noise x0 ~ N(0, I) at t = 0, a normalised motion x1 at t = 1, s = sigma_min.
//   path:            x_t = (1 - (1 - s) t) x0 + t x1
//   velocity target: u_t = d x_t / dt = x1 - (1 - s) x0          (the MFM baseline objective)
//   target-predictive (the paper's Eq. 5): the network G predicts x1 itself, loss ||G - x1||^2;
//   its velocity for sampling (Eq. 6): u = (G - (1 - s) x_t) / (1 - (1 - s) t).
// Shapes: motions [B, F, D] (batch, frames, features), times [B], masks [B, F] (true = valid frame).
#pragma once

#include <torch/torch.h>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace flowmotion::flow {

// x_t = (1 - (1 - s) t) x0 + t x1.  x0, x1: [B, F, D]; t: [B] -> [B, F, D].
torch::Tensor interpolate(const torch::Tensor& x0, const torch::Tensor& x1, const torch::Tensor& t, double sigma_min);

// The path's velocity x1 - (1 - s) x0 (independent of t).  x0, x1: [B, F, D] -> [B, F, D].
torch::Tensor velocity_target(const torch::Tensor& x0, const torch::Tensor& x1, double sigma_min);

// Squared error summed over features, averaged over the valid frames of the whole batch:
//   sum_{b,f valid} ||prediction[b,f] - target[b,f]||^2 / #valid.
// prediction, target: [B, F, D]; valid: [B, F] bool -> scalar. Throws when no frame is valid.
torch::Tensor masked_squared_error(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid);

// Velocity of a target prediction G at (x_t, t): (G - (1 - s) x_t) / (1 - (1 - s) t).
// G, x_t: [B, F, D]; t: [B]. Undefined at t = 1 when s = 0 (the solvers never evaluate it there).
torch::Tensor velocity_from_target(const torch::Tensor& target_prediction, const torch::Tensor& x_t, const torch::Tensor& t,
                                   double sigma_min);

// Its inverse, the clean motion a velocity points at: x1 = (1 - (1 - s) t) v + (1 - s) x_t, exact on
// the path; how the velocity objective's predictions are projected onto constraints.
torch::Tensor target_from_velocity(const torch::Tensor& velocity, const torch::Tensor& x_t, const torch::Tensor& t,
                                   double sigma_min);

// Classifier-free guidance (Ho & Salimans 2022) of one network's predictions with and without the
// condition: u + w (c - u), linear in the predictions, so the same for clean motions and velocities.
// conditional, unconditional: [B, F, D]; scale: [B] (one w a sample) -> [B, F, D].
torch::Tensor guided_prediction(const torch::Tensor& conditional, const torch::Tensor& unconditional, const torch::Tensor& scale);

// One training step's regression: the network sees (x_t, time) and is trained towards `target`.
struct TrainingExample {
  torch::Tensor x_t;     // [B, F, D]
  torch::Tensor time;    // [B], the network's time in [0, 1]
  torch::Tensor target;  // [B, F, D]
};

// What a flow network outputs: x1 itself (the paper's target-predictive objective) or the velocity
// x1 - (1 - s) x0 (the MFM baseline).
enum class Prediction { clean, velocity };

// x0 ~ N(0, I) and t ~ U[0, 1) per sample (LibTorch's default generator: x0 first, then t),
// x_t = interpolate(x0, x1, t), target x1 or velocity_target(x0, x1).  x1: [B, F, D].
TrainingExample training_example(const torch::Tensor& x1, double sigma_min, Prediction prediction);

enum class Solver { euler, midpoint, heun };

// "euler", "midpoint", "heun"; throws std::invalid_argument naming the choices otherwise.
Solver parse_solver(const std::string& name);
std::string solver_name(Solver solver);

// dx/dt = field(x, t), x: [B, F, D], t a scalar time shared by the batch.
using VelocityField = std::function<torch::Tensor(const torch::Tensor& x, double t)>;

// t_i = (i / steps)^exponent, i = 0..steps (steps + 1 points). Exponent 1 is the uniform grid; a
// larger one takes shorter steps near the noise at t = 0, where the paths bend most, as the spacing
// of Karras et al. (2022) does. Throws when steps < 1 or exponent is not a finite number > 0.
std::vector<double> time_grid(int steps, double exponent = 1.0);

// Integrates from x(grid.front()) = start over the increasing grid with one fixed step per interval:
//   euler:    x' = x + h f(x, t)
//   midpoint: x' = x + h f(x + h/2 f(x, t), t + h/2)
//   heun:     x' = x + h/2 (f(x, t) + f(x + h f(x, t), t + h)), except on an interval ending at t = 1,
//             which takes the Euler step, as Karras et al. (2022) do for their last step: the
//             target-predictive velocity is singular there when s = 0.
// Function evaluations: euler 1, midpoint 2, heun 2 per interval. Throws on a grid of fewer than two
// points or one that does not increase. `after_step(done, total)` runs after each interval; when it
// returns false the integration stops and throws Cancelled.
using StepCallback = std::function<bool(int done, int total)>;
torch::Tensor integrate(const VelocityField& field, const torch::Tensor& start, const std::vector<double>& grid, Solver solver,
                        const StepCallback& after_step = {});

class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace flowmotion::flow
