#include <gtest/gtest.h>

#include <cmath>
#include <new>
#include <stdexcept>

#include "optimizer/nlopt_minimise.hpp"

namespace opt = liftopt::optimizer;

namespace {

// Rosenbrock's valley, f = (1 - x)^2 + 100 (y - x^2)^2: minimum 0 at (1, 1), reached along a curved, narrow
// valley from the classic start (-1.2, 1), which is what makes it a test of the algorithm rather than luck.
double rosenbrock(std::span<const double> x, std::span<double> g) {
  const double a = 1 - x[0], b = x[1] - x[0] * x[0];
  if (!g.empty()) {
    g[0] = -2 * a - 400 * x[0] * b;
    g[1] = 200 * b;
  }
  return a * a + 100 * b * b;
}

opt::NloptSettings box(opt::NloptAlgorithm a, std::vector<double> lower, std::vector<double> upper) {
  opt::NloptSettings s;
  s.algorithm = a;
  s.lower = std::move(lower);
  s.upper = std::move(upper);
  s.xtol_rel = 1e-10;
  s.max_evaluations = 5000;
  return s;
}

struct ObjectiveFailed {
  int call;
};

}  // namespace

TEST(NloptMinimise, BobyqaFindsTheRosenbrockMinimum) {
  const opt::NloptResult r = opt::optimise_with_nlopt(rosenbrock, box(opt::NloptAlgorithm::bobyqa, {-2, -2}, {2, 2}), {-1.2, 1});
  EXPECT_TRUE(r.stopped_normally()) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-5);
  EXPECT_NEAR(r.x[1], 1.0, 1e-5);
  EXPECT_NEAR(r.value, 0.0, 1e-10);
  EXPECT_EQ(r.best_value, r.value);
  EXPECT_GT(r.evaluations, 10);
}

TEST(NloptMinimise, LbfgsUsesTheGradientOnRosenbrock) {
  int with_gradient = 0;
  const auto f = [&](std::span<const double> x, std::span<double> g) {
    with_gradient += g.size() == 2;
    return rosenbrock(x, g);
  };
  const opt::NloptResult r = opt::optimise_with_nlopt(f, box(opt::NloptAlgorithm::lbfgs, {-2, -2}, {2, 2}), {-1.2, 1});
  EXPECT_TRUE(r.usable()) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-5);
  EXPECT_NEAR(r.x[1], 1.0, 1e-5);
  EXPECT_EQ(with_gradient, r.evaluations);
}

TEST(NloptMinimise, DerivativeFreeAlgorithmsAreAskedNoGradient) {
  bool asked = false;
  const auto f = [&](std::span<const double> x, std::span<double> g) {
    asked = asked || !g.empty();
    return (x[0] - 0.5) * (x[0] - 0.5);
  };
  opt::optimise_with_nlopt(f, box(opt::NloptAlgorithm::cobyla, {0}, {1}), {0.1});
  EXPECT_FALSE(asked);
}

// -(x - 0.3)^2 - 2 (y + 0.4)^2 + 7: maximum 7 at (0.3, -0.4).
TEST(NloptMinimise, MaximisesAConcaveQuadratic) {
  const auto f = [](std::span<const double> x, std::span<double> g) {
    if (!g.empty()) g[0] = -2 * (x[0] - 0.3), g[1] = -4 * (x[1] + 0.4);
    return -(x[0] - 0.3) * (x[0] - 0.3) - 2 * (x[1] + 0.4) * (x[1] + 0.4) + 7;
  };
  for (const auto a : {opt::NloptAlgorithm::bobyqa, opt::NloptAlgorithm::cobyla, opt::NloptAlgorithm::lbfgs}) {
    opt::NloptSettings s = box(a, {-1, -1}, {1, 1});
    s.maximise = true;
    const opt::NloptResult r = opt::optimise_with_nlopt(f, s, {0.9, 0.9});
    EXPECT_TRUE(r.usable()) << opt::algorithm_name(a) << ": " << r.message;
    EXPECT_NEAR(r.x[0], 0.3, 1e-4) << opt::algorithm_name(a);
    EXPECT_NEAR(r.x[1], -0.4, 1e-4) << opt::algorithm_name(a);
    EXPECT_NEAR(r.value, 7.0, 1e-8) << opt::algorithm_name(a);
    EXPECT_GE(r.best_value, r.value - 1e-12) << opt::algorithm_name(a);
  }
}

// The unconstrained minimum (1, 1) lies outside the box [-2, 0.5] x [-2, 0.5]: no evaluation may leave the box,
// and the answer is on its edge x = 0.5 (where the valley floor y = x^2 = 0.25 is inside the box).
TEST(NloptMinimise, EveryEvaluationIsInsideTheBounds) {
  for (const auto a : {opt::NloptAlgorithm::bobyqa, opt::NloptAlgorithm::cobyla, opt::NloptAlgorithm::lbfgs}) {
    int outside = 0;
    const auto f = [&](std::span<const double> x, std::span<double> g) {
      for (const double v : x) outside += v < -2 || v > 0.5;
      return rosenbrock(x, g);
    };
    const opt::NloptResult r = opt::optimise_with_nlopt(f, box(a, {-2, -2}, {0.5, 0.5}), {-1.2, 0.4});
    EXPECT_EQ(outside, 0) << opt::algorithm_name(a);
    EXPECT_TRUE(r.usable()) << opt::algorithm_name(a) << ": " << r.message;
    EXPECT_NEAR(r.x[0], 0.5, 1e-4) << opt::algorithm_name(a);
    EXPECT_NEAR(r.x[1], 0.25, 1e-3) << opt::algorithm_name(a);
  }
}

TEST(NloptMinimise, TheObjectivesExceptionPropagatesUnchanged) {
  for (const auto a : {opt::NloptAlgorithm::bobyqa, opt::NloptAlgorithm::cobyla, opt::NloptAlgorithm::lbfgs}) {
    int calls = 0;
    const auto f = [&](std::span<const double> x, std::span<double> g) {
      if (++calls == 5) throw std::runtime_error("DEM run failed at call 5");
      return rosenbrock(x, g);
    };
    try {
      opt::optimise_with_nlopt(f, box(a, {-2, -2}, {2, 2}), {-1.2, 1});
      ADD_FAILURE() << opt::algorithm_name(a) << ": no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "DEM run failed at call 5") << opt::algorithm_name(a);
    }
    EXPECT_EQ(calls, 5) << opt::algorithm_name(a) << ": NLopt went on calling after the exception";
  }
}

// NLopt's C++ interface maps these two onto its own codes (and rethrows them with its own message); here they,
// and a type that is no std::exception at all, come back as thrown.
TEST(NloptMinimise, ExceptionsNloptWouldTranslateComeBackAsThrown) {
  const auto s = box(opt::NloptAlgorithm::bobyqa, {-2, -2}, {2, 2});
  const auto invalid = [](std::span<const double>, std::span<double>) -> double { throw std::invalid_argument("bad design value"); };
  try {
    opt::optimise_with_nlopt(invalid, s, {0, 0});
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "bad design value");
  }
  const auto memory = [](std::span<const double>, std::span<double>) -> double { throw std::bad_alloc(); };
  EXPECT_THROW(opt::optimise_with_nlopt(memory, s, {0, 0}), std::bad_alloc);
  int calls = 0;
  const auto other = [&](std::span<const double>, std::span<double>) -> double {
    if (++calls == 3) throw ObjectiveFailed{calls};
    return 1.0;
  };
  try {
    opt::optimise_with_nlopt(other, s, {0, 0});
    ADD_FAILURE() << "no exception";
  } catch (const ObjectiveFailed& e) {
    EXPECT_EQ(e.call, 3);
  }
}

TEST(NloptMinimise, MaxEvaluationsIsHonoured) {
  for (const auto a : {opt::NloptAlgorithm::bobyqa, opt::NloptAlgorithm::cobyla, opt::NloptAlgorithm::lbfgs}) {
    int calls = 0;
    const auto f = [&](std::span<const double> x, std::span<double> g) {
      ++calls;
      return rosenbrock(x, g);
    };
    opt::NloptSettings s = box(a, {-2, -2}, {2, 2});
    s.xtol_rel = 1e-15;  // far tighter than 12 evaluations can reach
    s.max_evaluations = 12;
    const opt::NloptResult r = opt::optimise_with_nlopt(f, s, {-1.2, 1});
    EXPECT_EQ(r.status, opt::NloptStatus::max_evaluations_reached) << opt::algorithm_name(a) << ": " << r.message;
    EXPECT_EQ(calls, 12) << opt::algorithm_name(a);
    EXPECT_EQ(r.evaluations, 12) << opt::algorithm_name(a);
    EXPECT_TRUE(r.stopped_normally());
  }
}

// The best evaluated point is tracked apart from NLopt's answer, and a NaN (here beyond x = 0.7, next to the
// minimum at 0.69) never counts as best.
TEST(NloptMinimise, BestEvaluatedPointSkipsNaN) {
  int nans = 0;
  const auto f = [&](std::span<const double> x, std::span<double>) {
    if (x[0] > 0.7) return ++nans, std::nan("");
    return (x[0] - 0.69) * (x[0] - 0.69);
  };
  opt::NloptSettings s = box(opt::NloptAlgorithm::cobyla, {0}, {1});
  s.max_evaluations = 40;
  const opt::NloptResult r = opt::optimise_with_nlopt(f, s, {0.5});
  EXPECT_GT(nans, 0);
  ASSERT_FALSE(r.best_x.empty()) << r.message << ", " << r.evaluations << " evaluations";
  EXPECT_LE(r.best_x[0], 0.7);
  EXPECT_FALSE(std::isnan(r.best_value));
}

TEST(NloptMinimise, WhatNloptRefusesIsAStatusWithItsReason) {
  const auto f = [](std::span<const double> x, std::span<double>) { return x[0] * x[0]; };
  // a start outside the box
  const opt::NloptResult outside = opt::optimise_with_nlopt(f, box(opt::NloptAlgorithm::cobyla, {0}, {1}), {3});
  EXPECT_EQ(outside.status, opt::NloptStatus::invalid_arguments);
  EXPECT_FALSE(outside.usable());
  EXPECT_NE(outside.message.find("refused"), std::string::npos) << outside.message;
  EXPECT_NE(outside.message.find("bounds"), std::string::npos) << outside.message;
  EXPECT_EQ(outside.evaluations, 0);
  // lower above upper
  const opt::NloptResult crossed = opt::optimise_with_nlopt(f, box(opt::NloptAlgorithm::bobyqa, {1, 1}, {0, 2}), {0.5, 1.5});
  EXPECT_EQ(crossed.status, opt::NloptStatus::invalid_arguments) << crossed.message;
}

TEST(NloptMinimise, MismatchedLengthsAndNoStoppingRuleAreProgrammerErrors) {
  const auto f = [](std::span<const double> x, std::span<double>) { return x[0]; };
  EXPECT_THROW(opt::optimise_with_nlopt(f, box(opt::NloptAlgorithm::cobyla, {0, 0}, {1}), {0.5}), std::invalid_argument);
  opt::NloptSettings s = box(opt::NloptAlgorithm::cobyla, {0}, {1});
  s.initial_step = {0.1, 0.1};
  EXPECT_THROW(opt::optimise_with_nlopt(f, s, {0.5}), std::invalid_argument);
  s = box(opt::NloptAlgorithm::cobyla, {0}, {1});
  s.xtol_rel = 0;
  s.max_evaluations = 0;
  EXPECT_THROW(opt::optimise_with_nlopt(f, s, {0.5}), std::invalid_argument);
}
