#include "flowmotion/model/flow.hpp"

#include <cmath>
#include <stdexcept>

namespace flowmotion::flow {
namespace {

// [B] -> [B, 1, 1], so a per-sample time broadcasts over frames and features.
torch::Tensor per_sample(const torch::Tensor& t, const torch::Tensor& like) {
  if (t.dim() != 1 || t.size(0) != like.size(0))
    throw std::invalid_argument("times must have shape [B] matching the batch of " + std::to_string(like.size(0)) + ", got " +
                                std::to_string(t.dim()) + "-d tensor");
  return t.to(like.dtype()).view({-1, 1, 1});
}

void require_same_shape(const torch::Tensor& a, const torch::Tensor& b, const char* what) {
  if (a.sizes() != b.sizes()) throw std::invalid_argument(std::string(what) + ": shapes differ");
}

// Time closest to 1 that counts as "the end of the path" for the Heun exception.
constexpr double kEndTolerance = 1e-12;

}  // namespace

torch::Tensor interpolate(const torch::Tensor& x0, const torch::Tensor& x1, const torch::Tensor& t, double sigma_min) {
  require_same_shape(x0, x1, "interpolate(x0, x1)");
  const torch::Tensor tt = per_sample(t, x1);
  return (1.0 - (1.0 - sigma_min) * tt) * x0 + tt * x1;
}

torch::Tensor velocity_target(const torch::Tensor& x0, const torch::Tensor& x1, double sigma_min) {
  require_same_shape(x0, x1, "velocity_target(x0, x1)");
  return x1 - (1.0 - sigma_min) * x0;
}

torch::Tensor guided_prediction(const torch::Tensor& conditional, const torch::Tensor& unconditional,
                                const torch::Tensor& scale) {
  require_same_shape(conditional, unconditional, "guided_prediction(conditional, unconditional)");
  if (scale.dim() != 1 || scale.size(0) != conditional.size(0))
    throw std::invalid_argument("guided_prediction: scale must be [B], one a sample");
  return unconditional + scale.to(conditional.scalar_type()).view({-1, 1, 1}) * (conditional - unconditional);
}

torch::Tensor masked_squared_error(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& valid) {
  require_same_shape(prediction, target, "masked_squared_error(prediction, target)");
  if (valid.dim() != 2 || valid.size(0) != prediction.size(0) || valid.size(1) != prediction.size(1))
    throw std::invalid_argument("masked_squared_error: mask must be [B, F] of the prediction");
  const torch::Tensor weights = valid.to(prediction.dtype());  // [B, F]
  const torch::Tensor count = weights.sum();
  if (count.item<double>() <= 0) throw std::invalid_argument("masked_squared_error: no valid frame");
  const torch::Tensor per_frame = (prediction - target).pow(2).sum(-1);  // [B, F]
  return (per_frame * weights).sum() / count;
}

torch::Tensor velocity_from_target(const torch::Tensor& target_prediction, const torch::Tensor& x_t, const torch::Tensor& t,
                                   double sigma_min) {
  require_same_shape(target_prediction, x_t, "velocity_from_target(G, x_t)");
  const torch::Tensor tt = per_sample(t, x_t);
  return (target_prediction - (1.0 - sigma_min) * x_t) / (1.0 - (1.0 - sigma_min) * tt);
}

torch::Tensor target_from_velocity(const torch::Tensor& velocity, const torch::Tensor& x_t, const torch::Tensor& t,
                                   double sigma_min) {
  require_same_shape(velocity, x_t, "target_from_velocity(v, x_t)");
  const torch::Tensor tt = per_sample(t, x_t);
  return (1.0 - (1.0 - sigma_min) * tt) * velocity + (1.0 - sigma_min) * x_t;
}

TrainingExample training_example(const torch::Tensor& x1, double sigma_min, Prediction prediction) {
  const torch::Tensor x0 = torch::randn_like(x1);
  const torch::Tensor t = torch::rand({x1.size(0)});
  const torch::Tensor target = prediction == Prediction::clean ? x1 : velocity_target(x0, x1, sigma_min);
  return {interpolate(x0, x1, t, sigma_min), t, target};
}

Solver parse_solver(const std::string& name) {
  if (name == "euler") return Solver::euler;
  if (name == "midpoint") return Solver::midpoint;
  if (name == "heun") return Solver::heun;
  throw std::invalid_argument("solver must be one of euler, midpoint, heun; got '" + name + "'");
}

std::string solver_name(Solver solver) {
  switch (solver) {
    case Solver::euler:
      return "euler";
    case Solver::midpoint:
      return "midpoint";
    case Solver::heun:
      return "heun";
  }
  throw std::invalid_argument("unknown solver");
}

std::vector<double> time_grid(int steps, double exponent) {
  if (steps < 1) throw std::invalid_argument("steps must be at least 1, got " + std::to_string(steps));
  if (!(std::isfinite(exponent) && exponent > 0))
    throw std::invalid_argument("the time grid's exponent must be a finite number > 0, got " + std::to_string(exponent));
  std::vector<double> grid(static_cast<size_t>(steps) + 1);
  for (int i = 0; i <= steps; ++i) grid[static_cast<size_t>(i)] = std::pow(static_cast<double>(i) / steps, exponent);
  return grid;
}

torch::Tensor integrate(const VelocityField& field, const torch::Tensor& start, const std::vector<double>& grid, Solver solver,
                        const StepCallback& after_step) {
  if (grid.size() < 2) throw std::invalid_argument("time grid needs at least two points");
  for (size_t i = 1; i < grid.size(); ++i)
    if (!(grid[i] > grid[i - 1]))
      throw std::invalid_argument("time grid must increase strictly (point " + std::to_string(i) + ")");
  torch::Tensor x = start;
  for (size_t i = 0; i + 1 < grid.size(); ++i) {
    const double t = grid[i];
    const double h = grid[i + 1] - t;
    const torch::Tensor slope = field(x, t);
    switch (solver) {
      case Solver::euler:
        x = x + h * slope;
        break;
      case Solver::midpoint:
        x = x + h * field(x + 0.5 * h * slope, t + 0.5 * h);
        break;
      case Solver::heun:
        if (grid[i + 1] >= 1.0 - kEndTolerance) x = x + h * slope;
        else x = x + 0.5 * h * (slope + field(x + h * slope, grid[i + 1]));
        break;
    }
    const int total = static_cast<int>(grid.size()) - 1;
    if (after_step && !after_step(static_cast<int>(i) + 1, total)) throw Cancelled();
  }
  return x;
}

}  // namespace flowmotion::flow
