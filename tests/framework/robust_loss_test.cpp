// Robust losses (robust_loss.h) against their closed forms and finite differences, the row
// blocks of LeastSquaresProblem, and iteratively reweighted least squares (Gauss-Newton,
// Levenberg-Marquardt) and NLopt on the robustified cost against a direct minimisation of that
// cost written here by hand.
#include "pkmcal/framework/robust_loss.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/robust_calibration.h"
#include "pkmcal/plugins/nlopt_optimizer.h"

using namespace pkmcal;
using Catch::Matchers::Contains;

namespace {

// r_k = a + b t_k - y_k, `per_row` copies of it per row (the copies weighted 1, 2, ...), over
// blocks a and b: a line fit, row k's block holding per_row residuals.
class LineResidual final : public Constraint {
 public:
  LineResidual(std::vector<double> t, std::vector<double> y, int per_row = 1)
      : t_(std::move(t)), y_(std::move(y)), per_row_(per_row) {}
  std::string Name() const override { return "LineResidual"; }
  int NumResiduals() const override { return static_cast<int>(t_.size()) * per_row_; }
  std::vector<int> BlockSizes() const override { return {1, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"a", "b"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (size_t k = 0; k < t_.size(); ++k) {
      for (int c = 0; c < per_row_; ++c) {
        const size_t i = k * static_cast<size_t>(per_row_) + static_cast<size_t>(c);
        const double f = c + 1.0;
        residuals[i] = f * (blocks[0][0] + blocks[1][0] * t_[k] - y_[k]);
        if (jacobians && jacobians[0]) jacobians[0][i] = f;
        if (jacobians && jacobians[1]) jacobians[1][i] = f * t_[k];
      }
    }
  }

 private:
  std::vector<double> t_, y_;
  int per_row_;
};

// A term of 3 residuals (not a multiple of the rows): r = a - 1 for each.
class PriorResidual final : public Constraint {
 public:
  std::string Name() const override { return "PriorResidual"; }
  int NumResiduals() const override { return 3; }
  std::vector<int> BlockSizes() const override { return {1}; }
  std::vector<std::string> BlockRoles() const override { return {"a"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (int i = 0; i < 3; ++i) {
      residuals[i] = blocks[0][0] - 1.0;
      if (jacobians && jacobians[0]) jacobians[0][i] = 1.0;
    }
  }
};

// Ten points on y = 0.5 + 2 t with small deterministic "noise", and two gross outliers.
struct LineData {
  std::vector<double> t, y;
};
LineData Data() {
  LineData d;
  for (int k = 0; k < 12; ++k) {
    const double t = 0.1 * k;
    double y = 0.5 + 2.0 * t + 0.01 * std::sin(3.0 * k + 1.0);
    if (k == 3) y += 1.5;
    if (k == 8) y -= 2.0;
    d.t.push_back(t);
    d.y.push_back(y);
  }
  return d;
}

// The robust cost 1/2 sum rho((a + b t - y)^2), from the closed forms written out here.
double HandCost(const std::string& loss, double scale, const LineData& d, double a, double b) {
  const double bb = scale * scale;
  double cost = 0.0;
  for (size_t k = 0; k < d.t.size(); ++k) {
    const double r = a + b * d.t[k] - d.y[k];
    const double s = r * r;
    if (loss == "huber") {
      cost += s <= bb ? s : 2.0 * scale * std::abs(r) - bb;
    } else if (loss == "cauchy") {
      cost += bb * std::log(1.0 + s / bb);
    } else {
      FAIL("no hand cost for " << loss);
    }
  }
  return 0.5 * cost;
}

// A direct minimisation of HandCost: a grid around (a0, b0), zoomed in 40 times by 4.
std::pair<double, double> GridMinimum(const std::string& loss, double scale, const LineData& d,
                                      double a0, double b0) {
  double a = a0, b = b0, half = 4.0;
  for (int zoom = 0; zoom < 40; ++zoom) {
    double best = HUGE_VAL, best_a = a, best_b = b;
    for (int i = -20; i <= 20; ++i) {
      for (int j = -20; j <= 20; ++j) {
        const double ta = a + half * i / 20.0, tb = b + half * j / 20.0;
        const double c = HandCost(loss, scale, d, ta, tb);
        if (c < best) {
          best = c;
          best_a = ta;
          best_b = tb;
        }
      }
    }
    a = best_a;
    b = best_b;
    half /= 4.0;
  }
  return {a, b};
}

}  // namespace

TEST_CASE("Robust losses match their closed forms", "[robust]") {
  double rho[3];
  // huber, a = 2 (b = 4): inside s, 1, 0; at s = 9 (|r| = 3): 2*2*3 - 4 = 8, weight 2/3.
  const auto huber = MakeRobustLoss("huber", 2.0);
  huber->Evaluate(1.0, rho);
  CHECK(rho[0] == Approx(1.0));
  CHECK(rho[1] == Approx(1.0));
  huber->Evaluate(9.0, rho);
  CHECK(rho[0] == Approx(8.0));
  CHECK(rho[1] == Approx(2.0 / 3.0));
  // cauchy, a = 1: rho(e - 1) = log(e) = 1, weight 1 / e.
  const auto cauchy = MakeRobustLoss("cauchy", 1.0);
  cauchy->Evaluate(std::exp(1.0) - 1.0, rho);
  CHECK(rho[0] == Approx(1.0));
  CHECK(rho[1] == Approx(std::exp(-1.0)));
  // soft_l1, a = 1: rho(3) = 2 (sqrt(4) - 1) = 2, weight 1/2.
  const auto soft = MakeRobustLoss("soft_l1", 1.0);
  soft->Evaluate(3.0, rho);
  CHECK(rho[0] == Approx(2.0));
  CHECK(rho[1] == Approx(0.5));
  // tukey, a = 2: rho(2) = 4/3 (1 - 0.5^3) = 7/6, weight 0.25; beyond a: 4/3 and 0.
  const auto tukey = MakeRobustLoss("tukey", 2.0);
  tukey->Evaluate(2.0, rho);
  CHECK(rho[0] == Approx(7.0 / 6.0));
  CHECK(rho[1] == Approx(0.25));
  tukey->Evaluate(5.0, rho);
  CHECK(rho[0] == Approx(4.0 / 3.0));
  CHECK(rho[1] == 0.0);
  // Every loss is a plain square near 0.
  for (const std::string& name : RobustLossNames()) {
    const auto loss = MakeRobustLoss(name, 0.3);
    loss->Evaluate(0.0, rho);
    CHECK(rho[0] == 0.0);
    CHECK(rho[1] == Approx(1.0));
    CHECK(loss->Name() == name);
    CHECK(loss->scale() == 0.3);
  }
}

TEST_CASE("Robust losses' derivatives match finite differences", "[robust]") {
  const double a = 0.7;  // b = 0.49
  for (const std::string& name : RobustLossNames()) {
    const auto loss = MakeRobustLoss(name, a);
    // Away from the kinks of huber and tukey at s = b.
    for (const double s : {0.01, 0.2, 0.4, 0.6, 1.3, 4.0}) {
      const double h = 1e-6;
      double lo[3], hi[3], at[3];
      loss->Evaluate(s - h, lo);
      loss->Evaluate(s + h, hi);
      loss->Evaluate(s, at);
      INFO(name << " at s = " << s);
      CHECK(at[1] == Approx((hi[0] - lo[0]) / (2 * h)).margin(1e-8));
      CHECK(at[2] == Approx((hi[1] - lo[1]) / (2 * h)).margin(1e-6));
      CHECK(loss->Weight(s) == at[1]);
      CHECK(loss->Rho(s) == at[0]);
    }
  }
}

TEST_CASE("Unknown losses and bad scales are usage errors", "[robust]") {
  CHECK_THROWS_MATCHES(
      MakeRobustLoss("lorentz", 1.0), UsageError,
      Catch::Matchers::Message("unknown loss 'lorentz' (valid: huber, soft_l1, cauchy, tukey)"));
  for (const double scale : {0.0, -1e-3, HUGE_VAL, std::nan("")}) {
    CHECK_THROWS_AS(MakeRobustLoss("huber", scale), UsageError);
  }
}

TEST_CASE("A problem's row blocks: cost, weights and norms", "[robust]") {
  const LineData d = Data();
  ParameterStore store;
  store.AddScalar("a", 0.0);
  store.AddScalar("b", 0.0);
  LeastSquaresProblem problem(&store);
  // Two residuals per row (r and 2r): a row's block norm^2 is 5 r^2.
  problem.AddTerm(std::make_shared<LineResidual>(d.t, d.y, 2), {"a", "b"});
  problem.AddTerm(std::make_shared<PriorResidual>(), {"a"});  // 3 residuals: not per row
  problem.SetFree("a");
  problem.SetFree("b");
  Eigen::VectorXd r;
  problem.Evaluate(&r, nullptr);
  const int rows = static_cast<int>(d.t.size());
  CHECK(problem.Cost(r) == 0.5 * r.squaredNorm());  // no loss yet
  CHECK(problem.ResidualWeights(r).isOnes());
  const Eigen::VectorXd s = problem.RowSquaredNorms(r, rows);
  for (int k = 0; k < rows; ++k) CHECK(s[k] == Approx(5.0 * d.y[k] * d.y[k]));
  const std::vector<int> row_of = problem.ResidualRows(rows);
  CHECK(row_of[0] == 0);
  CHECK(row_of[1] == 0);
  CHECK(row_of[2] == 1);
  CHECK(row_of[2 * rows] == -1);  // the prior's residuals

  const double scale = 0.5;
  problem.SetRowLoss(MakeRobustLoss("cauchy", scale), rows);
  double expected = 0.0;
  for (int k = 0; k < rows; ++k) expected += 0.25 * std::log(1.0 + s[k] / 0.25);
  expected += 3.0;  // the prior's three residuals of -1, plain squares
  CHECK(problem.Cost(r) == Approx(0.5 * expected));
  const Eigen::VectorXd w = problem.ResidualWeights(r);
  for (int k = 0; k < rows; ++k) {
    CHECK(w[2 * k] == Approx(1.0 / (1.0 + s[k] / 0.25)));
    CHECK(w[2 * k + 1] == w[2 * k]);
  }
  CHECK(w.tail(3).isOnes());
  CHECK(problem.RowWeights(r).size() == rows);
  CHECK_THROWS(problem.SetRowLoss(MakeRobustLoss("cauchy", scale), 0));
}

TEST_CASE("IRLS and NLopt minimise the robust cost a direct search finds", "[robust]") {
  const LineData d = Data();
  GaussNewtonOptimizer gn;
  LevenbergMarquardtOptimizer lm;
  NloptOptimizer lbfgs("LD_LBFGS");
  NloptOptimizer bobyqa("LN_BOBYQA");
  // The usual start: the plain least-squares line, by the closed form of simple regression.
  double mt = 0.0, my = 0.0, stt = 0.0, sty = 0.0;
  for (size_t k = 0; k < d.t.size(); ++k) {
    mt += d.t[k] / d.t.size();
    my += d.y[k] / d.t.size();
  }
  for (size_t k = 0; k < d.t.size(); ++k) {
    stt += (d.t[k] - mt) * (d.t[k] - mt);
    sty += (d.t[k] - mt) * (d.y[k] - my);
  }
  const double b_plain = sty / stt, a_plain = my - b_plain * mt;
  for (const std::string loss : {"huber", "cauchy"}) {
    const double scale = 0.05;
    const auto [a_star, b_star] = GridMinimum(loss, scale, d, 0.0, 0.0);
    // The outliers pull a plain fit away; the robust minimum is near the true line.
    CHECK(std::abs(a_star - 0.5) < 0.05);
    CHECK(std::abs(b_star - 2.0) < 0.1);
    for (const Optimizer* optimizer : std::vector<const Optimizer*>{&gn, &lm, &lbfgs, &bobyqa}) {
      ParameterStore store;
      store.AddScalar("a", a_plain);
      store.AddScalar("b", b_plain);
      LeastSquaresProblem problem(&store);
      problem.AddTerm(std::make_shared<LineResidual>(d.t, d.y), {"a", "b"});
      problem.SetFree("a");
      problem.SetFree("b");
      problem.SetRowLoss(MakeRobustLoss(loss, scale), static_cast<int>(d.t.size()));
      const SolverSummary summary = optimizer->Solve(problem, SolverOptions{200, 1e-12, 1e-15});
      INFO(loss << " with " << optimizer->Name() << ": " << summary.TerminationText());
      CHECK(summary.termination != Termination::kFailure);
      CHECK(store.Get("a").value[0] == Approx(a_star).margin(2e-6));
      CHECK(store.Get("b").value[0] == Approx(b_star).margin(4e-6));
      // rms_history stays the plain RMS of the residuals.
      Eigen::VectorXd r;
      problem.Evaluate(&r, nullptr);
      CHECK(summary.final_rms() == Approx(std::sqrt(r.squaredNorm() / r.size())));
    }
  }
}

TEST_CASE("Normalised residuals: the chi-squared equivalent deviate", "[robust]") {
  CHECK(EquivalentDeviate(9.0, 1) == Approx(3.0));
  CHECK(EquivalentDeviate(0.0, 3) == 0.0);
  // chi^2_2 has the upper tail exp(-x/2): at x = 2 ln(1 / P(|N| > 3)) it is 3 sigmas.
  const double tail3 = std::erfc(3.0 / std::sqrt(2.0));
  CHECK(EquivalentDeviate(2.0 * std::log(1.0 / tail3), 2) == Approx(3.0).epsilon(1e-9));
  // Beyond double's tail: still monotonic and large.
  CHECK(EquivalentDeviate(1e6, 3) > 100.0);
  // A robust scale from the median: k = 1, norms |N(0, sigma^2)| have median 0.6745 sigma.
  RowResiduals part;
  part.block_size = 1;
  part.norms = {0.6744897501960817, 0.1, 5.0};  // median 0.6745 -> sigma 1
  CHECK(RobustSigma(part, 1e-9) == Approx(1.0).epsilon(1e-9));
  part.norms = {0.0, 0.0, 0.0};
  CHECK(RobustSigma(part, 1e-9) == 1e-9);
}
