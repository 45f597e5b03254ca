// Calibration plans: validation refuses plans that cannot run and says why; Order() puts
// dependencies first; RunPlan chains stages (a stage's output is the next one's data) and
// refuses sub-problems whose data do not determine their parameters. Expected values come from
// closed-form least squares (means and normal equations by hand).
#include "pkmcal/framework/calibration_plan.h"

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;
using Catch::Matchers::Contains;
using BlockNames = std::vector<std::string>;

namespace {

/// r = slope * x + offset - y: one row of a straight-line fit. Blocks slope (1), offset (1).
class LineRow final : public Constraint {
 public:
  LineRow(double x, double y) : x_(x), y_(y) {}
  std::string Name() const override { return "line-row"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {1, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"slope", "offset"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    residuals[0] = blocks[0][0] * x_ + blocks[1][0] - y_;
    if (!jacobians) return;
    if (jacobians[0]) jacobians[0][0] = x_;
    if (jacobians[1]) jacobians[1][0] = 1.0;
  }

 private:
  double x_, y_;
};

/// A stage whose builder must never be called (for plans that only validate).
Stage MakeStage(std::string name, std::vector<std::string> depends_on = {},
                std::vector<std::string> consumes = {}, std::vector<std::string> produces = {}) {
  Stage stage;
  stage.name = std::move(name);
  stage.depends_on = std::move(depends_on);
  stage.consumes = std::move(consumes);
  stage.produces = std::move(produces);
  stage.build = [](const ParameterStore&) -> std::vector<SubProblem> {
    FAIL("a builder ran during validation");
    return {};
  };
  return stage;
}

/// Validate() throws PlanError whose message contains every one of `words`; Order() too.
void RequirePlanError(const CalibrationPlan& plan, const std::vector<std::string>& words) {
  for (int call = 0; call < 2; ++call) {
    INFO((call == 0 ? "Validate()" : "Order()"));
    try {
      if (call == 0) {
        plan.Validate();
      } else {
        (void)plan.Order();
      }
      FAIL("no PlanError thrown");
    } catch (const PlanError& error) {
      const std::string message = error.what();
      for (const std::string& word : words) CHECK_THAT(message, Contains(word));
    }
  }
}

int Position(const std::vector<int>& order, int stage) {
  return static_cast<int>(std::find(order.begin(), order.end(), stage) - order.begin());
}

}  // namespace

TEST_CASE("CalibrationPlan: a two-stage cycle is refused naming both stages", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("alpha-stage", {"beta-stage"}));
  plan.AddStage(MakeStage("beta-stage", {"alpha-stage"}));
  RequirePlanError(plan, {"alpha-stage", "beta-stage", "cycle"});
}

TEST_CASE("CalibrationPlan: a longer cycle is refused naming its stages", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("root-stage"));
  plan.AddStage(MakeStage("first", {"root-stage", "third"}));
  plan.AddStage(MakeStage("second", {"first"}));
  plan.AddStage(MakeStage("third", {"second"}));
  RequirePlanError(plan, {"first", "second", "third", "cycle"});
}

TEST_CASE("CalibrationPlan: a stage depending on itself is refused naming it", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("fine"));
  plan.AddStage(MakeStage("narcissus", {"fine", "narcissus"}));
  RequirePlanError(plan, {"narcissus"});
}

TEST_CASE("CalibrationPlan: a dependency on an unknown stage is refused naming both", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("fine"));
  plan.AddStage(MakeStage("dependent", {"fine", "nonexistent-stage"}));
  RequirePlanError(plan, {"dependent", "nonexistent-stage"});
}

TEST_CASE("CalibrationPlan: two stages of the same name are refused", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("twin"));
  plan.AddStage(MakeStage("twin"));
  RequirePlanError(plan, {"twin"});
}

TEST_CASE("CalibrationPlan: a consumed block that nothing produces is refused naming it",
          "[plan]") {
  CalibrationPlan plan;
  plan.initial().AddScalar("given", 1.0);
  plan.AddStage(MakeStage("producer", {}, {"given"}, {"made"}));
  plan.AddStage(MakeStage("consumer", {"producer"}, {"given", "made", "phantom-block"}));
  RequirePlanError(plan, {"consumer", "phantom-block"});
}

TEST_CASE("CalibrationPlan: a block produced only by a stage that is not an ancestor is refused",
          "[plan]") {
  SECTION("a sibling produces it") {
    CalibrationPlan plan;
    plan.AddStage(MakeStage("root-stage", {}, {}, {"shared"}));
    plan.AddStage(MakeStage("sibling", {"root-stage"}, {}, {"sibling-block"}));
    plan.AddStage(MakeStage("reader", {"root-stage"}, {"shared", "sibling-block"}));
    RequirePlanError(plan, {"reader", "sibling-block"});
  }
  SECTION("a stage that depends on the consumer produces it") {
    CalibrationPlan plan;
    plan.AddStage(MakeStage("reader", {}, {"later-block"}));
    plan.AddStage(MakeStage("later", {"reader"}, {}, {"later-block"}));
    RequirePlanError(plan, {"reader", "later-block"});
  }
  SECTION("the consumer itself produces it") {
    CalibrationPlan plan;
    plan.AddStage(MakeStage("reader", {}, {"own-block"}, {"own-block"}));
    RequirePlanError(plan, {"reader", "own-block"});
  }
}

TEST_CASE("CalibrationPlan: blocks from transitive ancestors and the initial store are accepted",
          "[plan]") {
  CalibrationPlan plan;
  plan.initial().AddScalar("given", 1.0);
  plan.AddStage(MakeStage("grandparent", {}, {"given"}, {"old-block"}));
  plan.AddStage(MakeStage("parent", {"grandparent"}, {}, {"new-block"}));
  plan.AddStage(MakeStage("child", {"parent"}, {"given", "old-block", "new-block"}));
  CHECK_NOTHROW(plan.Validate());
  CHECK(plan.Order() == std::vector<int>{0, 1, 2});
}

TEST_CASE("CalibrationPlan: a diamond is ordered with dependencies first", "[plan]") {
  // Declared in reverse: merge depends on left and right, both depend on root.
  CalibrationPlan plan;
  plan.AddStage(MakeStage("merge", {"left", "right"}, {"l", "r"}));
  plan.AddStage(MakeStage("left", {"root"}, {"base"}, {"l"}));
  plan.AddStage(MakeStage("right", {"root"}, {"base"}, {"r"}));
  plan.AddStage(MakeStage("root", {}, {}, {"base"}));
  REQUIRE_NOTHROW(plan.Validate());
  const std::vector<int> order = plan.Order();
  REQUIRE(order.size() == 4);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  CHECK(sorted == std::vector<int>{0, 1, 2, 3});
  const int merge = Position(order, 0), left = Position(order, 1), right = Position(order, 2),
            root = Position(order, 3);
  CHECK(root < left);
  CHECK(root < right);
  CHECK(left < merge);
  CHECK(right < merge);
}

TEST_CASE("CalibrationPlan: Order keeps declaration order among independent stages", "[plan]") {
  SECTION("no dependencies at all") {
    CalibrationPlan plan;
    plan.AddStage(MakeStage("first"));
    plan.AddStage(MakeStage("second"));
    plan.AddStage(MakeStage("third"));
    CHECK(plan.Order() == std::vector<int>{0, 1, 2});
  }
  SECTION("the two arms of a diamond") {
    CalibrationPlan plan;
    plan.AddStage(MakeStage("merge", {"left", "right"}));
    plan.AddStage(MakeStage("left", {"root"}));
    plan.AddStage(MakeStage("right", {"root"}));
    plan.AddStage(MakeStage("root"));
    // root is the only stage ready first; then left and right, in declaration order.
    CHECK(plan.Order() == std::vector<int>{3, 1, 2, 0});
  }
}

namespace {

struct LineData {
  std::vector<double> x, y;
};

/// Rows y = 2 x + 0.7 plus seeded noise.
LineData MakeLineData() {
  RandomStream random(301);
  LineData data;
  for (int i = 0; i < 12; ++i) {
    const double x = -1.0 + 2.0 * i / 11.0;
    data.x.push_back(x);
    data.y.push_back(2.0 * x + 0.7 + random.Gaussian(0.01));
  }
  return data;
}

/// Stage "offset": the line's offset b with the slope fixed at the initial "slope" (2).
Stage OffsetStage(const LineData& data) {
  Stage stage;
  stage.name = "offset";
  stage.consumes = {"slope"};
  stage.produces = {"b"};
  stage.build = [data](const ParameterStore& parameters) {
    SubProblem part;
    part.label = "the line";
    part.blocks->Put(parameters.Get("slope"));
    part.blocks->AddScalar("b", 0.0);
    part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
    for (size_t i = 0; i < data.x.size(); ++i) {
      part.problem->AddTerm(std::make_shared<LineRow>(data.x[i], data.y[i]),
                            BlockNames{"slope", "b"});
    }
    part.problem->SetFree("b");
    part.write_back = [](const ParameterStore& solved, ParameterStore& out) {
      out.Put(solved.Get("b"));
    };
    std::vector<SubProblem> parts;
    parts.push_back(std::move(part));
    return parts;
  };
  return stage;
}

/// Stage "refit": a slope a2 through the origin, fitted to the data y - b with b from "offset"
/// taken as data (not as a block).
Stage RefitStage(const LineData& data) {
  Stage stage;
  stage.name = "refit";
  stage.depends_on = {"offset"};
  stage.consumes = {"b"};
  stage.produces = {"a2"};
  stage.build = [data](const ParameterStore& parameters) {
    const double b = parameters.Get("b").value[0];
    SubProblem part;
    part.label = "through the origin";
    part.blocks->AddScalar("a2", 1.0);
    part.blocks->AddScalar("zero", 0.0);
    part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
    for (size_t i = 0; i < data.x.size(); ++i) {
      part.problem->AddTerm(std::make_shared<LineRow>(data.x[i], data.y[i] - b),
                            BlockNames{"a2", "zero"});
    }
    part.problem->SetFree("a2");
    part.write_back = [](const ParameterStore& solved, ParameterStore& out) {
      out.Put(solved.Get("a2"));
    };
    std::vector<SubProblem> parts;
    parts.push_back(std::move(part));
    return parts;
  };
  return stage;
}

}  // namespace

TEST_CASE("RunPlan: the second stage fits with the first stage's result as data", "[plan]") {
  const LineData data = MakeLineData();
  // Closed forms: b = mean(y - 2 x); a2 = sum x (y - b) / sum x^2.
  double b = 0.0;
  for (size_t i = 0; i < data.x.size(); ++i) b += data.y[i] - 2.0 * data.x[i];
  b /= static_cast<double>(data.x.size());
  double sxy = 0.0, sxx = 0.0;
  for (size_t i = 0; i < data.x.size(); ++i) {
    sxy += data.x[i] * (data.y[i] - b);
    sxx += data.x[i] * data.x[i];
  }
  const double a2 = sxy / sxx;

  CalibrationPlan plan;
  plan.initial().AddScalar("slope", 2.0);
  // Declared in the wrong order: the plan must run "offset" first.
  plan.AddStage(RefitStage(data));
  plan.AddStage(OffsetStage(data));
  const GaussNewtonOptimizer optimizer;
  const CalibrationResult result = RunPlan(plan, optimizer);

  REQUIRE(result.stages.size() == 2);
  CHECK(result.stages[0].name == "offset");
  CHECK(result.stages[1].name == "refit");
  REQUIRE(result.stages[0].parts.size() == 1);
  REQUIRE(result.stages[1].parts.size() == 1);
  CHECK(result.stages[0].parts[0].label == "the line");
  CHECK(result.stages[1].parts[0].label == "through the origin");
  CHECK(result.stages[0].parts[0].summary.converged());
  CHECK(result.stages[1].parts[0].summary.converged());

  REQUIRE(result.parameters);
  CHECK(result.parameters->Get("slope").value[0] == 2.0);  // fixed: untouched
  CHECK(result.parameters->Get("b").value[0] == Approx(b).margin(1e-12));
  CHECK(result.parameters->Get("a2").value[0] == Approx(a2).margin(1e-12));
  // The plan's own initial values are not modified by running it.
  CHECK_FALSE(plan.initial().Has("b"));

  // The reported standard deviation of b: sqrt(s^2 / m), s^2 = |r|^2 / (m - 1).
  double rss = 0.0;
  for (size_t i = 0; i < data.x.size(); ++i) {
    const double r = 2.0 * data.x[i] + b - data.y[i];
    rss += r * r;
  }
  const double m = static_cast<double>(data.x.size());
  const auto& std_dev = result.stages[0].parts[0].std_dev_by_block;
  REQUIRE(std_dev.size() == 1);
  CHECK(std_dev[0].first == "b");
  REQUIRE(std_dev[0].second.size() == 1);
  CHECK(std_dev[0].second[0] == Approx(std::sqrt(rss / (m - 1.0) / m)).epsilon(1e-9));
}

namespace {

/// Counts Solve calls, delegating to Gauss-Newton.
class CountingOptimizer final : public Optimizer {
 public:
  std::string Name() const override { return "counting"; }
  SolverSummary Solve(LeastSquaresProblem& problem, const SolverOptions& options) const override {
    ++calls;
    return GaussNewtonOptimizer().Solve(problem, options);
  }
  mutable std::atomic<int> calls{0};
};

/// A stage with two limbs fitting slope and offset; limb 2's rows all have the same x.
Stage TwoLimbStage(const std::string& name, bool limb2_degenerate, int limb2_rows = 8) {
  Stage stage;
  stage.name = name;
  stage.produces = {};
  stage.build = [limb2_degenerate, limb2_rows](const ParameterStore&) {
    std::vector<SubProblem> parts;
    for (int limb = 1; limb <= 2; ++limb) {
      SubProblem part;
      part.label = "limb " + std::to_string(limb);
      part.limb = limb;
      const std::string slope = "limb" + std::to_string(limb) + ".slope";
      const std::string offset = "limb" + std::to_string(limb) + ".offset";
      part.blocks->AddScalar(slope, 1.0);
      part.blocks->AddScalar(offset, 0.0);
      part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
      const int rows = limb == 2 ? limb2_rows : 8;
      for (int i = 0; i < rows; ++i) {
        const double x = (limb == 2 && limb2_degenerate) ? 0.3 : 0.1 * i;
        part.problem->AddTerm(std::make_shared<LineRow>(x, 3.0 * x - 1.0),
                              BlockNames{slope, offset});
      }
      part.problem->SetFree(slope);
      part.problem->SetFree(offset);
      part.write_back = [](const ParameterStore&, ParameterStore&) {};
      parts.push_back(std::move(part));
    }
    return parts;
  };
  return stage;
}

}  // namespace

TEST_CASE("RunPlan: data that do not determine a parameter throw DegenerateDataError", "[plan]") {
  SECTION("all rows identical") {
    // line-stage runs after good-stage.
    CalibrationPlan ordered;
    Stage good = TwoLimbStage("good-stage", false);
    Stage bad = TwoLimbStage("line-stage", true);
    bad.depends_on = {"good-stage"};
    ordered.AddStage(std::move(good));
    ordered.AddStage(std::move(bad));
    const CountingOptimizer optimizer;
    try {
      (void)RunPlan(ordered, optimizer);
      FAIL("no DegenerateDataError thrown");
    } catch (const DegenerateDataError& error) {
      const std::string message = error.what();
      CHECK_THAT(message, Contains("line-stage"));
      CHECK_THAT(message, Contains("limb 2"));
      CHECK_THAT(message, Contains("limb2.slope"));
      CHECK_THAT(message, !Contains("limb1"));
    }
    // good-stage's two limbs were solved; nothing of line-stage (limb 1 included) was.
    CHECK(optimizer.calls == 2);
  }
  SECTION("fewer rows than parameters") {
    CalibrationPlan plan;
    plan.AddStage(TwoLimbStage("short-stage", false, 1));
    const GaussNewtonOptimizer optimizer;
    try {
      (void)RunPlan(plan, optimizer);
      FAIL("no DegenerateDataError thrown");
    } catch (const DegenerateDataError& error) {
      const std::string message = error.what();
      CHECK_THAT(message, Contains("short-stage"));
      CHECK_THAT(message, Contains("limb 2"));
      CHECK_THAT(message, Contains("limb2."));
    }
  }
}

TEST_CASE("RunPlan: a plan that cannot run throws PlanError before building anything", "[plan]") {
  CalibrationPlan plan;
  plan.AddStage(MakeStage("alpha-stage", {"beta-stage"}));
  plan.AddStage(MakeStage("beta-stage", {"alpha-stage"}));
  const GaussNewtonOptimizer optimizer;
  CHECK_THROWS_AS(RunPlan(plan, optimizer), PlanError);
}

TEST_CASE("LeastSquaresProblem::AddTerm: a constraint over a missing block throws naming it",
          "[plan]") {
  ParameterStore store;
  store.AddUnitVector("limb1.n", Eigen::Vector3d::UnitZ());
  store.AddScalar("limb1.d", 0.5);
  LeastSquaresProblem problem(&store);
  const auto constraint = std::make_shared<PointOnPlane>(Pose{});
  try {
    problem.AddTerm(constraint, BlockNames{"limb1.n", "limb1.d", "limb1.missing-s"});
    FAIL("no Error thrown");
  } catch (const Error& error) {
    const std::string message = error.what();
    CHECK_THAT(message, Contains("limb1.missing-s"));
    CHECK_THAT(message, Contains("point-on-plane"));
  }
  CHECK(problem.NumTerms() == 0);
  CHECK(problem.NumResiduals() == 0);

  // A block of the wrong size, and the wrong number of blocks, are refused too.
  store.AddScalar("limb1.s-scalar", 0.0);
  try {
    problem.AddTerm(constraint, BlockNames{"limb1.n", "limb1.d", "limb1.s-scalar"});
    FAIL("no Error thrown");
  } catch (const Error& error) {
    CHECK_THAT(std::string(error.what()), Contains("limb1.s-scalar"));
  }
  CHECK_THROWS_AS(problem.AddTerm(constraint, BlockNames{"limb1.n", "limb1.d"}), Error);
  CHECK(problem.NumTerms() == 0);
}
