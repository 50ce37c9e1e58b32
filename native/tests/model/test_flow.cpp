#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/model/flow.hpp"

namespace fl = flowmotion::flow;

namespace {

torch::Tensor randn(std::vector<int64_t> shape, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::randn(shape, torch::kFloat64);
}

double max_abs(const torch::Tensor& a) { return a.abs().max().item<double>(); }

// dx/dt = rate * x: x(t) = x(0) exp(rate t).
fl::VelocityField exponential_field(double rate) {
  return [rate](const torch::Tensor& x, double) { return rate * x; };
}

double error_at_one(fl::Solver solver, const std::vector<double>& grid, double rate) {
  const torch::Tensor start = torch::ones({1, 1, 1}, torch::kFloat64);
  const torch::Tensor end = fl::integrate(exponential_field(rate), start, grid, solver);
  return std::abs(end.item<double>() - std::exp(rate));
}

}  // namespace

TEST(Flow, PathEndsAtNoiseAndTargetAndMovesWithTheVelocityTarget) {
  const auto x0 = randn({3, 5, 4}, 1), x1 = randn({3, 5, 4}, 2);
  for (double s : {0.0, 0.1}) {
    const auto zero = torch::zeros({3}, torch::kFloat64), one = torch::ones({3}, torch::kFloat64);
    EXPECT_LT(max_abs(fl::interpolate(x0, x1, zero, s) - x0), 1e-12);
    EXPECT_LT(max_abs(fl::interpolate(x0, x1, one, s) - (s * x0 + x1)), 1e-12);
    // Central difference of the path equals its stated velocity, per-sample times.
    const auto t = torch::tensor({0.2, 0.5, 0.9}, torch::kFloat64);
    const double e = 1e-6;
    const auto numeric = (fl::interpolate(x0, x1, t + e, s) - fl::interpolate(x0, x1, t - e, s)) / (2 * e);
    EXPECT_LT(max_abs(numeric - fl::velocity_target(x0, x1, s)), 1e-8);
  }
}

TEST(Flow, MaskedSquaredErrorAveragesOverValidFramesOnly) {
  // Two clips of 3 frames, 2 features; clip 1 has one padded frame holding a huge error.
  auto prediction = torch::zeros({2, 3, 2}, torch::kFloat64);
  auto target = torch::zeros({2, 3, 2}, torch::kFloat64);
  target[0][0][0] = 1.0;    // squared error 1
  target[0][2][1] = 2.0;    // 4
  target[1][1][0] = 3.0;    // 9
  target[1][2][0] = 100.0;  // padded: ignored
  const auto valid = torch::tensor({1, 1, 1, 1, 1, 0}, torch::kBool).view({2, 3});
  // (1 + 4 + 9) / 5 valid frames.
  EXPECT_NEAR(fl::masked_squared_error(prediction, target, valid).item<double>(), 14.0 / 5.0, 1e-12);
  EXPECT_THROW(fl::masked_squared_error(prediction, target, torch::zeros({2, 3}, torch::kBool)), std::invalid_argument);
}

TEST(Flow, GuidedPredictionMovesFromTheUnconditionalPastTheConditionalByTheScale) {
  const auto conditional = torch::full({2, 1, 1}, 3.0, torch::kFloat64), unconditional = torch::ones({2, 1, 1}, torch::kFloat64);
  // u + w (c - u) for w = 0 (u), 2.5 (1 + 2.5 * 2 = 6), one scale a sample.
  const auto guided = fl::guided_prediction(conditional, unconditional, torch::tensor({0.0, 2.5}, torch::kFloat64));
  EXPECT_DOUBLE_EQ(guided[0].item<double>(), 1.0);
  EXPECT_DOUBLE_EQ(guided[1].item<double>(), 6.0);
  EXPECT_THROW(fl::guided_prediction(conditional, unconditional, torch::ones({3})), std::invalid_argument);
  EXPECT_THROW(fl::guided_prediction(conditional, torch::ones({2, 1, 2}), torch::ones({2})), std::invalid_argument);
}

TEST(Flow, VelocityFromTargetAtKnownPoints) {
  const auto g = torch::full({1, 1, 1}, 3.0, torch::kFloat64);
  const auto x = torch::full({1, 1, 1}, 1.0, torch::kFloat64);
  const auto half = torch::full({1}, 0.5, torch::kFloat64);
  // s = 0: (3 - 1) / 0.5 = 4.  s = 0.1: (3 - 0.9) / (1 - 0.45) = 2.1 / 0.55.
  EXPECT_NEAR(fl::velocity_from_target(g, x, half, 0.0).item<double>(), 4.0, 1e-12);
  EXPECT_NEAR(fl::velocity_from_target(g, x, half, 0.1).item<double>(), 2.1 / 0.55, 1e-12);
}

TEST(Flow, PerfectTargetGivesThePathVelocity) {
  // On the path, G = x1 must convert to x1 - (1 - s) x0 at every t.
  const auto x0 = randn({2, 4, 3}, 3), x1 = randn({2, 4, 3}, 4);
  const auto t = torch::tensor({0.0, 0.7}, torch::kFloat64);
  for (double s : {0.0, 1e-3, 0.2}) {
    const auto xt = fl::interpolate(x0, x1, t, s);
    EXPECT_LT(max_abs(fl::velocity_from_target(x1, xt, t, s) - fl::velocity_target(x0, x1, s)), 1e-12);
  }
}

TEST(Flow, SamplingWithAPerfectTargetReachesItExactly) {
  // The target-predictive field of a constant G has straight-line solutions, which every solver
  // follows exactly, landing on G at t = 1 (s = 0) even in one step.
  const auto x0 = randn({2, 4, 3}, 5), x1 = randn({2, 4, 3}, 6);
  const fl::VelocityField field = [&](const torch::Tensor& x, double t) {
    return fl::velocity_from_target(x1, x, torch::full({x.size(0)}, t, torch::kFloat64), 0.0);
  };
  for (auto solver : {fl::Solver::euler, fl::Solver::midpoint, fl::Solver::heun})
    for (int steps : {1, 3, 10})
      EXPECT_LT(max_abs(fl::integrate(field, x0, fl::time_grid(steps), solver) - x1), 1e-12)
          << fl::solver_name(solver) << " " << steps;
}

TEST(Flow, SolversConvergeAtTheirOrder) {
  // Halving the step divides the error by 2^order: 2 for Euler, 4 for midpoint and Heun.
  const double rate = -1.3;
  const struct {
    fl::Solver solver;
    double order;
  } cases[] = {{fl::Solver::euler, 1.0}, {fl::Solver::midpoint, 2.0}, {fl::Solver::heun, 2.0}};
  for (const auto& c : cases) {
    const double coarse = error_at_one(c.solver, fl::time_grid(40), rate);
    const double fine = error_at_one(c.solver, fl::time_grid(80), rate);
    EXPECT_NEAR(std::log2(coarse / fine), c.order, 0.1) << fl::solver_name(c.solver);
  }
}

TEST(Flow, OneStepOfEachSolverMatchesItsFormula) {
  // dx/dt = x + t from x(0) = 1 over [0, 0.5] (not ending at 1, so Heun takes its corrector):
  //   euler:    1 + 0.5 * 1 = 1.5
  //   midpoint: x_mid = 1 + 0.25 * 1 = 1.25, f = 1.25 + 0.25 = 1.5, x = 1 + 0.75 = 1.75
  //   heun:     x_pred = 1.5, f_end = 1.5 + 0.5 = 2, x = 1 + 0.25 * (1 + 2) = 1.75
  const fl::VelocityField field = [](const torch::Tensor& x, double t) { return x + t; };
  const auto start = torch::ones({1, 1, 1}, torch::kFloat64);
  const std::vector<double> grid = {0.0, 0.5};
  EXPECT_NEAR(fl::integrate(field, start, grid, fl::Solver::euler).item<double>(), 1.5, 1e-12);
  EXPECT_NEAR(fl::integrate(field, start, grid, fl::Solver::midpoint).item<double>(), 1.75, 1e-12);
  EXPECT_NEAR(fl::integrate(field, start, grid, fl::Solver::heun).item<double>(), 1.75, 1e-12);
}

TEST(Flow, NonUniformGridsConverge) {
  // A grid crowded near t = 1 (t_i = 1 - (1 - i/N)^2) still converges at second order for midpoint.
  auto grid = [](int n) {
    std::vector<double> g(static_cast<size_t>(n) + 1);
    for (int i = 0; i <= n; ++i) g[static_cast<size_t>(i)] = 1.0 - std::pow(1.0 - double(i) / n, 2);
    return g;
  };
  const double coarse = error_at_one(fl::Solver::midpoint, grid(40), 2.0);
  const double fine = error_at_one(fl::Solver::midpoint, grid(80), 2.0);
  EXPECT_NEAR(std::log2(coarse / fine), 2.0, 0.15);
  // One crowded near t = 0 (time_grid's exponent 2): Euler at first order, midpoint at second.
  for (const auto& [solver, order] : {std::pair{fl::Solver::euler, 1.0}, std::pair{fl::Solver::midpoint, 2.0}}) {
    const double power_coarse = error_at_one(solver, fl::time_grid(40, 2.0), 2.0);
    const double power_fine = error_at_one(solver, fl::time_grid(80, 2.0), 2.0);
    EXPECT_NEAR(std::log2(power_coarse / power_fine), order, 0.15) << fl::solver_name(solver);
  }
}

TEST(Flow, TimeGridsArePowersOfTheUniformOne) {
  EXPECT_EQ(fl::time_grid(4), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(fl::time_grid(4, 2.0), (std::vector<double>{0.0, 0.0625, 0.25, 0.5625, 1.0}));
  const auto root = fl::time_grid(2, 0.5);
  EXPECT_NEAR(root[1], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(root.back(), 1.0);
  for (double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) EXPECT_THROW(fl::time_grid(4, bad), std::invalid_argument);
}

TEST(Flow, BadArgumentsAreRejected) {
  EXPECT_THROW(fl::time_grid(0), std::invalid_argument);
  EXPECT_THROW(fl::parse_solver("rk4"), std::invalid_argument);
  EXPECT_EQ(fl::parse_solver("heun"), fl::Solver::heun);
  const auto start = torch::ones({1, 1, 1});
  EXPECT_THROW(fl::integrate(exponential_field(1), start, {0.0}, fl::Solver::euler), std::invalid_argument);
  EXPECT_THROW(fl::integrate(exponential_field(1), start, {0.0, 0.5, 0.5}, fl::Solver::euler), std::invalid_argument);
}
