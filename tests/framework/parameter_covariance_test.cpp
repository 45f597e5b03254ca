// The plan's covariance (parameter_covariance.h) on a two-stage linear plan whose covariance is
// known in closed form: stage A fits a = mean(y) to y_i = a + e_i; stage B fits b to
// z_i = a + b + f_i with A's estimate of a. Then b = mean(z) - a, and with the residual
// variances s_y^2, s_z^2 (sample variances, m - 1 degrees of freedom):
//   Var(a) = s_y^2 / m,  Var(b) = s_z^2 / m + Var(a),  Cov(a, b) = -Var(a).
// Stage B is built two ways: reading a as a constant block of its problem, and with a baked
// into its data when it is built (z_i - a), which only rebuilding the stage can see.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;

namespace {

// residual_i = sum of the (scalar) blocks - data_i.
class SumMinusData final : public Constraint {
 public:
  SumMinusData(std::vector<double> data, int blocks) : data_(std::move(data)), blocks_(blocks) {}
  std::string Name() const override { return "sum minus data"; }
  int NumResiduals() const override { return static_cast<int>(data_.size()); }
  std::vector<int> BlockSizes() const override { return std::vector<int>(blocks_, 1); }
  std::vector<std::string> BlockRoles() const override {
    return std::vector<std::string>(blocks_, "x");
  }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    double sum = 0.0;
    for (int k = 0; k < blocks_; ++k) sum += blocks[k][0];
    for (size_t i = 0; i < data_.size(); ++i) residuals[i] = sum - data_[i];
    for (int k = 0; k < blocks_; ++k) {
      if (!jacobians || !jacobians[k]) continue;
      for (size_t i = 0; i < data_.size(); ++i) jacobians[k][i] = 1.0;
    }
  }

 private:
  std::vector<double> data_;
  int blocks_;
};

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double SampleVariance(const std::vector<double>& v) {
  const double mean = Mean(v);
  double s = 0;
  for (double x : v) s += (x - mean) * (x - mean);
  return s / static_cast<double>(v.size() - 1);
}

SubProblem Part(const ParameterStore& parameters, const std::vector<std::string>& copied,
                const std::string& free, std::vector<double> data) {
  SubProblem part;
  part.label = "all";
  for (const std::string& name : copied) part.blocks->Add(parameters.Get(name));
  part.problem = std::make_unique<LeastSquaresProblem>(part.blocks.get());
  part.problem->AddTerm(
      std::make_shared<SumMinusData>(std::move(data), static_cast<int>(copied.size())), copied);
  part.problem->SetFree(free);
  part.write_back = [free](const ParameterStore& solved, ParameterStore& out) {
    out.Put(solved.Get(free));
  };
  return part;
}

}  // namespace

TEST_CASE("Plan covariance: a two-stage linear plan against its closed form", "[uncertainty]") {
  const int m = 50;
  RandomStream random(3);
  std::vector<double> y, z;
  for (int i = 0; i < m; ++i) {
    y.push_back(0.3 + 0.01 * random.Gaussian());
    z.push_back(0.3 + 0.7 + 0.02 * random.Gaussian());
  }
  for (bool baked : {false, true}) {
    CAPTURE(baked);
    CalibrationPlan plan;
    plan.initial().AddScalar("a", 0.0);
    plan.initial().AddScalar("b", 0.0);
    plan.AddStage({"A", {}, {"a"}, {"a"}, [y](const ParameterStore& p) {
                     std::vector<SubProblem> parts;
                     parts.push_back(Part(p, {"a"}, "a", y));
                     return parts;
                   }});
    plan.AddStage({"B", {"A"}, {"a", "b"}, {"b"}, [z, baked](const ParameterStore& p) {
                     std::vector<SubProblem> parts;
                     if (baked) {
                       std::vector<double> w = z;
                       for (double& x : w) x -= p.Get("a").value[0];
                       parts.push_back(Part(p, {"b"}, "b", w));
                     } else {
                       parts.push_back(Part(p, {"a", "b"}, "b", z));
                     }
                     return parts;
                   }});
    PlanRunOptions run_options;
    run_options.covariance = true;
    const CalibrationResult result = RunPlan(plan, GaussNewtonOptimizer(), run_options);
    REQUIRE(RunPlan(plan, GaussNewtonOptimizer()).covariance.empty());  // only on request
    const ParameterCovariance& c = result.covariance;
    REQUIRE(c.parameters == std::vector<std::string>{"a[1]", "b[1]"});
    const double var_a = SampleVariance(y) / m;
    const double var_b = SampleVariance(z) / m + var_a;
    CHECK(c.matrix(0, 0) == Approx(var_a).epsilon(1e-6));
    CHECK(c.matrix(1, 1) == Approx(var_b).epsilon(1e-6));
    CHECK(c.matrix(0, 1) == Approx(-var_a).epsilon(1e-6));
    CHECK(c.matrix(1, 0) == Approx(-var_a).epsilon(1e-6));
  }
}
