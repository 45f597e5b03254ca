// The NLopt adapter on small problems whose minimisers are known from their construction:
// a plane through exact points (unit normal on S2, so the manifold handling is exercised), a
// plane through perturbed points (minimiser by the SVD closed form of orthogonal regression)
// and an exponential curve through exact samples (Euclidean).

#include "pkmcal/plugins/nlopt_optimizer.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/parameter_block.h"

namespace pkmcal {
namespace {

const std::vector<std::string> kAlgorithms = {"LD_SLSQP",  "LD_LBFGS",   "LD_MMA",
                                              "LD_CCSAQ",  "LD_TNEWTON", "LN_BOBYQA",
                                              "LN_COBYLA", "LN_SBPLX",   "LN_NELDERMEAD"};

// r = n.p - d: the signed distance of p from the plane {x : n.x = d} (n unit).
class PlaneDistance final : public Constraint {
 public:
  explicit PlaneDistance(const Eigen::Vector3d& p) : p_(p) {}
  std::string Name() const override { return "plane-distance"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {3, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"n", "d"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> n(blocks[0]);
    residuals[0] = n.dot(p_) - blocks[1][0];
    if (jacobians && jacobians[0]) {
      for (int k = 0; k < 3; ++k) jacobians[0][k] = p_[k];
    }
    if (jacobians && jacobians[1]) jacobians[1][0] = -1.0;
  }

 private:
  Eigen::Vector3d p_;
};

// r = a exp(b t) + c - y over theta = (a, b, c).
class ExponentialSample final : public Constraint {
 public:
  ExponentialSample(double t, double y) : t_(t), y_(y) {}
  std::string Name() const override { return "exponential-sample"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {3}; }
  std::vector<std::string> BlockRoles() const override { return {"theta"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    const double a = blocks[0][0], b = blocks[0][1], c = blocks[0][2];
    const double e = std::exp(b * t_);
    residuals[0] = a * e + c - y_;
    if (jacobians && jacobians[0]) {
      jacobians[0][0] = e;
      jacobians[0][1] = a * t_ * e;
      jacobians[0][2] = 1.0;
    }
  }

 private:
  double t_, y_;
};

// r = |p - c| - R over the centre c (2) and the radius R.
class PointOnCircle final : public Constraint {
 public:
  explicit PointOnCircle(const Eigen::Vector2d& p) : p_(p) {}
  std::string Name() const override { return "point-on-circle"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {2, 1}; }
  std::vector<std::string> BlockRoles() const override { return {"c", "R"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    const Eigen::Vector2d v = p_ - Eigen::Vector2d(blocks[0][0], blocks[0][1]);
    const double distance = v.norm();
    residuals[0] = distance - blocks[1][0];
    if (jacobians && jacobians[0]) {
      jacobians[0][0] = -v.x() / distance;
      jacobians[0][1] = -v.y() / distance;
    }
    if (jacobians && jacobians[1]) jacobians[1][0] = -1.0;
  }

 private:
  Eigen::Vector2d p_;
};

// r = x - 1, but NaN (or an exception) once x passes `wall`: a start at 0 reaches it.
class WalledResidual final : public Constraint {
 public:
  WalledResidual(double wall, bool throws) : wall_(wall), throws_(throws) {}
  std::string Name() const override { return "walled"; }
  int NumResiduals() const override { return 1; }
  std::vector<int> BlockSizes() const override { return {1}; }
  std::vector<std::string> BlockRoles() const override { return {"x"}; }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    const double x = blocks[0][0];
    if (x > wall_ && throws_) throw std::runtime_error("walled residual: x beyond the wall");
    residuals[0] = x > wall_ ? std::numeric_limits<double>::quiet_NaN() : x - 1.0;
    if (jacobians && jacobians[0]) jacobians[0][0] = 1.0;
  }

 private:
  double wall_;
  bool throws_;
};

// The plane of the tests: its normal is close to the z axis, so the unit-vector manifold's
// tangent basis switches between the start and the minimiser (the least aligned axis changes
// from y to x): a gradient in the wrong chart would show.
const Eigen::Vector3d kNormal = Eigen::Vector3d(0.01, -0.02, 1.0).normalized();
constexpr double kOffset = 0.25;  // m

// 16 points on a 0.6 m square of the plane, each moved along the normal by heights[i].
std::vector<Eigen::Vector3d> PlanePoints(const std::vector<double>& heights) {
  const Eigen::Matrix<double, 3, 2> B = UnitVectorManifold::TangentBasis(kNormal);
  std::vector<Eigen::Vector3d> points;
  const double grid[] = {-0.3, -0.1, 0.1, 0.3};
  for (double s : grid) {
    for (double t : grid) {
      const double h = heights.empty() ? 0.0 : heights[points.size()];
      points.push_back(kOffset * kNormal + s * B.col(0) + (t + 0.05 * s) * B.col(1) + h * kNormal);
    }
  }
  return points;
}

struct PlaneFit {
  ParameterStore store;
  std::unique_ptr<LeastSquaresProblem> problem;
};

// Starts ~0.05 rad and 20 mm away from the plane.
void BuildPlaneFit(PlaneFit& fit, const std::vector<Eigen::Vector3d>& points) {
  fit.store.AddUnitVector("n", Eigen::Vector3d(0.05, 0.03, 1.0).normalized());
  fit.store.AddScalar("d", kOffset + 0.02);
  fit.problem = std::make_unique<LeastSquaresProblem>(&fit.store);
  for (const Eigen::Vector3d& p : points) {
    fit.problem->AddTerm(std::make_shared<PlaneDistance>(p), std::vector<std::string>{"n", "d"});
  }
  fit.problem->SetFree("n");
  fit.problem->SetFree("d");
}

// Orthogonal regression in closed form: the normal is the right singular vector of the
// centred points with the smallest singular value, the offset n.centroid.
void SvdPlane(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* n, double* d) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centroid += p;
  centroid /= static_cast<double>(points.size());
  Eigen::MatrixXd A(points.size(), 3);
  for (size_t i = 0; i < points.size(); ++i) A.row(i) = (points[i] - centroid).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  *n = svd.matrixV().col(2);
  if (n->dot(kNormal) < 0) *n = -*n;
  *d = n->dot(centroid);
}

double Angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Heights of +-0.1 mm in a fixed, uncorrelated pattern.
std::vector<double> Heights() {
  std::vector<double> h;
  for (int i = 0; i < 16; ++i) h.push_back(1e-4 * ((i * 7) % 5 - 2) / 2.0);
  return h;
}

constexpr double kA = 0.5, kB = -1.3, kC = 0.1;

struct CurveFit {
  ParameterStore store;
  std::unique_ptr<LeastSquaresProblem> problem;
};

void BuildCurveFit(CurveFit& fit) {
  fit.store.AddEuclidean("theta", Eigen::Vector3d(0.45, -1.2, 0.12));
  fit.problem = std::make_unique<LeastSquaresProblem>(&fit.store);
  for (int k = 0; k <= 20; ++k) {
    const double t = 0.1 * k;
    fit.problem->AddTerm(std::make_shared<ExponentialSample>(t, kA * std::exp(kB * t) + kC),
                         std::vector<std::string>{"theta"});
  }
  fit.problem->SetFree("theta");
}

// 12 exact points on three quarters of a circle of radius 0.3 m about (0.12, -0.05) m;
// the start is 20-30 mm off.
const Eigen::Vector2d kCentre(0.12, -0.05);
constexpr double kRadius = 0.3;

struct CircleFit {
  ParameterStore store;
  std::unique_ptr<LeastSquaresProblem> problem;
};

void BuildCircleFit(CircleFit& fit) {
  fit.store.AddEuclidean("c", Eigen::Vector2d(0.1, -0.03));
  fit.store.AddScalar("R", 0.27);
  fit.problem = std::make_unique<LeastSquaresProblem>(&fit.store);
  for (int k = 0; k < 12; ++k) {
    const double phi = 1.5 * std::numbers::pi * k / 11.0;
    const Eigen::Vector2d p = kCentre + kRadius * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    fit.problem->AddTerm(std::make_shared<PointOnCircle>(p), std::vector<std::string>{"c", "R"});
  }
  fit.problem->SetFree("c");
  fit.problem->SetFree("R");
}

void CheckWellFormed(const SolverSummary& summary, double start_rms,
                     const LeastSquaresProblem& problem) {
  REQUIRE_FALSE(summary.rms_history.empty());
  CHECK(summary.rms_history.front() == start_rms);
  CHECK(summary.evaluations >= summary.iterations + 1);  // + the start
  CHECK(static_cast<int>(summary.rms_history.size()) == summary.iterations + 1);
  for (size_t k = 1; k < summary.rms_history.size(); ++k) {
    CHECK(summary.rms_history[k] <= summary.rms_history[k - 1]);
  }
  // The problem is left at the best point found.
  CHECK(problem.Rms() == summary.final_rms());
}

std::string Message(const std::string& algorithm) {
  try {
    NloptOptimizer optimizer(algorithm);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("NloptOptimizer: names and registry family", "[nlopt]") {
  CHECK(NloptOptimizer("LD_SLSQP").Name() == "nlopt:LD_SLSQP");
  CHECK(NloptOptimizer("LD_LBFGS").UsesGradient());
  CHECK_FALSE(NloptOptimizer("LN_BOBYQA").UsesGradient());
  OptimizerRegistry registry;
  RegisterNloptOptimizers(registry);
  const std::vector<std::string> names = registry.Names();
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    CHECK(std::find(names.begin(), names.end(), "nlopt:" + algorithm) != names.end());
    CHECK(registry.Create("nlopt:" + algorithm)->Name() == "nlopt:" + algorithm);
  }
  // Any local algorithm, not only the listed ones.
  CHECK(registry.Create("nlopt:LN_PRAXIS")->Name() == "nlopt:LN_PRAXIS");
  const std::vector<std::string> local = NloptOptimizer::LocalAlgorithms();
  CHECK(std::find(local.begin(), local.end(), "LD_TNEWTON_PRECOND_RESTART") != local.end());
  CHECK(std::find(local.begin(), local.end(), "GN_DIRECT") == local.end());
  CHECK(std::find(local.begin(), local.end(), "LD_LBFGS_NOCEDAL") == local.end());
}

TEST_CASE("NloptOptimizer: an unknown name is a usage error listing the valid names", "[nlopt]") {
  const std::string message = Message("LD_NOSUCH");
  CAPTURE(message);
  CHECK(message.find("unknown NLopt algorithm 'LD_NOSUCH'") != std::string::npos);
  for (const std::string& algorithm : kAlgorithms) {
    CHECK(message.find("nlopt:" + algorithm) != std::string::npos);
  }
  OptimizerRegistry registry;
  RegisterNloptOptimizers(registry);
  CHECK_THROWS_AS(registry.Create("nlopt:"), UsageError);
  CHECK_THROWS_AS(registry.Create("nlopt:ld_slsqp"), UsageError);
  CHECK(Message("NLOPT_LD_SLSQP").find("drop the NLOPT_ prefix") != std::string::npos);
  CHECK(Message("LD_LBFGS_NOCEDAL").find("not compiled") != std::string::npos);
}

TEST_CASE("NloptOptimizer: global algorithms are refused as usage errors", "[nlopt]") {
  for (const char* algorithm :
       {"GN_DIRECT", "GN_DIRECT_L", "GD_STOGO", "GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_AGS",
        "GN_MLSL", "GD_MLSL_LDS", "G_MLSL", "G_MLSL_LDS"}) {
    const std::string message = Message(algorithm);
    CAPTURE(algorithm, message);
    CHECK(message.find("global optimizer") != std::string::npos);
    CHECK(message.find("nlopt:LN_BOBYQA") != std::string::npos);
  }
  CHECK(Message("AUGLAG").find("needs a subsidiary optimizer") != std::string::npos);
  CHECK(Message("AUGLAG_EQ").find("nlopt:LD_AUGLAG_EQ") != std::string::npos);
}

// Tolerances. Noise-free data: the minimiser is the construction's plane exactly and the
// cost is 1/2 |J e|^2 for a parameter error e, so a stop at a step below 1e-10 leaves e at
// about that size times the conditioning of J (the points span 0.6 m, J's singular values
// lie within a factor ~5): 1e-8 rad / m is 100 times that margin, and 1e5 times below the
// ~1e-3 corrections of a calibration.
TEST_CASE("NloptOptimizer: every algorithm fits a plane through exact points on S2", "[nlopt]") {
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    PlaneFit fit;
    BuildPlaneFit(fit, PlanePoints({}));
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    const Eigen::Vector3d n = fit.store.Get("n").value;
    const double d = fit.store.Get("d").value[0];
    CAPTURE(summary.message, summary.iterations, summary.evaluations, summary.final_rms());
    CHECK(summary.converged());
    CHECK(std::abs(n.norm() - 1.0) < 1e-15);
    CHECK(Angle(n, kNormal) < 1e-8);
    CHECK(std::abs(d - kOffset) < 1e-8);
    CHECK(summary.final_rms() < 1e-9);
    // With the exact chart gradient these take 35-55 evaluations; with J^T r taken as the
    // gradient in the base's chart (wrong once the tangent basis switches) 90-840.
    if (NloptOptimizer(algorithm).UsesGradient()) CHECK(summary.evaluations < 80);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

// Perturbed points: the minimiser has RMS ~7e-5 m; its closed form is the SVD. Near it the
// cost is flat to second order, so derivative-free methods stop where the cost's change
// falls to rounding: ~sqrt(eps) relative in the parameters, times the scale of the
// problem, ~1e-8 m; 1e-7 rad / m is a tenth of a micrometre over the 0.6 m plane.
TEST_CASE("NloptOptimizer: every algorithm reaches the SVD plane through perturbed points",
          "[nlopt]") {
  const std::vector<Eigen::Vector3d> points = PlanePoints(Heights());
  Eigen::Vector3d n_svd;
  double d_svd = 0.0;
  SvdPlane(points, &n_svd, &d_svd);
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    PlaneFit fit;
    BuildPlaneFit(fit, points);
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    const Eigen::Vector3d n = fit.store.Get("n").value;
    const double d = fit.store.Get("d").value[0];
    CAPTURE(summary.message, summary.iterations, summary.evaluations, summary.final_rms());
    CHECK(summary.converged());
    CHECK(Angle(n, n_svd) < 1e-7);
    CHECK(std::abs(d - d_svd) < 1e-7);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

// Exact points: as for the exact plane, 1e-8 m is 100 times the 1e-10 step tolerance.
TEST_CASE("NloptOptimizer: every algorithm fits a circle through exact points", "[nlopt]") {
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    CircleFit fit;
    BuildCircleFit(fit);
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    const Eigen::Vector2d c = fit.store.Get("c").value;
    const double R = fit.store.Get("R").value[0];
    const double error = std::max((c - kCentre).lpNorm<Eigen::Infinity>(), std::abs(R - kRadius));
    CAPTURE(summary.message, summary.iterations, summary.evaluations, summary.final_rms());
    CHECK(summary.converged());
    CHECK(error < 1e-8);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

// An ill-conditioned fit: the columns e^(bt), a t e^(bt) and 1 of J are nearly dependent over
// t in [0, 2], so a stop at a 1e-10 step leaves larger errors than on the plane: measured
// 1.2e-8 or less (LD_MMA), 3e-8 for LN_COBYLA, whose linear models crawl along the valley
// (~19000 evaluations over ~24 rounds). 1e-7 bounds them all.
TEST_CASE("NloptOptimizer: every algorithm fits an ill-conditioned exponential", "[nlopt]") {
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    CurveFit fit;
    BuildCurveFit(fit);
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    const Eigen::Vector3d theta = fit.store.Get("theta").value;
    const double error = (theta - Eigen::Vector3d(kA, kB, kC)).lpNorm<Eigen::Infinity>();
    CAPTURE(summary.message, summary.iterations, summary.evaluations, summary.final_rms());
    CHECK(summary.converged());
    CHECK(error < 1e-7);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

TEST_CASE("NloptOptimizer: running out of rounds is max-iterations with NLopt's code", "[nlopt]") {
  CurveFit fit;
  BuildCurveFit(fit);
  const double start_rms = fit.problem->Rms();
  SolverOptions options;
  options.max_iterations = 2;
  const SolverSummary summary = NloptOptimizer("LN_COBYLA").Solve(*fit.problem, options);
  CAPTURE(summary.message);
  CHECK(summary.termination == Termination::kMaxIterations);
  CHECK(summary.TerminationText() == "max-iterations");
  CHECK(summary.message.find("NLOPT_MAXEVAL_REACHED (5)") != std::string::npos);
  CHECK(summary.evaluations == 1 + 2 * 200 * (3 + 1));
  CHECK(summary.final_rms() < start_rms);
  CheckWellFormed(summary, start_rms, *fit.problem);
}

TEST_CASE("NloptOptimizer: the AUGLAG family runs without crashing", "[nlopt]") {
  for (const char* algorithm : {"LD_AUGLAG", "LN_AUGLAG", "LD_AUGLAG_EQ", "LN_AUGLAG_EQ"}) {
    CAPTURE(algorithm);
    PlaneFit fit;
    BuildPlaneFit(fit, PlanePoints({}));
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    CAPTURE(summary.message, summary.iterations, summary.evaluations);
    CHECK(summary.converged());
    CHECK(Angle(fit.store.Get("n").value, kNormal) < 1e-8);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

TEST_CASE("NloptOptimizer: every local algorithm NLopt offers runs on the S2 plane", "[nlopt]") {
  const std::vector<Eigen::Vector3d> points = PlanePoints(Heights());
  Eigen::Vector3d n_svd;
  double d_svd = 0.0;
  SvdPlane(points, &n_svd, &d_svd);
  for (const std::string& algorithm : NloptOptimizer::LocalAlgorithms()) {
    CAPTURE(algorithm);
    PlaneFit fit;
    BuildPlaneFit(fit, points);
    const double start_rms = fit.problem->Rms();
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(*fit.problem, SolverOptions());
    const Eigen::Vector3d n = fit.store.Get("n").value;
    const double d = fit.store.Get("d").value[0];
    CAPTURE(summary.message, summary.iterations, summary.evaluations, summary.final_rms());
    CHECK(summary.converged());
    CHECK(Angle(n, n_svd) < 1e-7);
    CHECK(std::abs(d - d_svd) < 1e-7);
    CheckWellFormed(summary, start_rms, *fit.problem);
  }
}

TEST_CASE("NloptOptimizer: two runs give the same result bit for bit", "[nlopt]") {
  // LN_PRAXIS draws random numbers; the others must not depend on the process state either.
  for (const char* algorithm : {"LN_PRAXIS", "LN_NELDERMEAD", "LD_SLSQP"}) {
    CAPTURE(algorithm);
    const NloptOptimizer optimizer(algorithm);
    PlaneFit first, second;
    BuildPlaneFit(first, PlanePoints(Heights()));
    BuildPlaneFit(second, PlanePoints(Heights()));
    const SolverSummary a = optimizer.Solve(*first.problem, SolverOptions());
    {  // Something in between that uses NLopt's random stream.
      CurveFit other;
      BuildCurveFit(other);
      NloptOptimizer("LN_PRAXIS").Solve(*other.problem, SolverOptions());
    }
    const SolverSummary b = optimizer.Solve(*second.problem, SolverOptions());
    CHECK(a.converged());
    CHECK(a.iterations == b.iterations);
    CHECK(a.evaluations == b.evaluations);
    CHECK(a.rms_history == b.rms_history);
    CHECK(a.message == b.message);
    CHECK(first.store.Get("n").value == second.store.Get("n").value);
    CHECK(first.store.Get("d").value == second.store.Get("d").value);
  }
}

TEST_CASE("NloptOptimizer: a NaN residual is a failure, not a crash", "[nlopt]") {
  SECTION("NaN at the start") {
    ParameterStore store;
    store.AddScalar("x", 2.0);  // beyond the wall at 0.5
    LeastSquaresProblem problem(&store);
    problem.AddTerm(std::make_shared<WalledResidual>(0.5, false), std::vector<std::string>{"x"});
    problem.SetFree("x");
    for (const std::string& algorithm : kAlgorithms) {
      CAPTURE(algorithm);
      const SolverSummary summary = NloptOptimizer(algorithm).Solve(problem, SolverOptions());
      CHECK(summary.termination == Termination::kFailure);
      CHECK(summary.message.find("non-finite residual") != std::string::npos);
      CHECK(store.Get("x").value[0] == 2.0);
    }
  }
  SECTION("NaN on the way") {
    for (const std::string& algorithm : kAlgorithms) {
      CAPTURE(algorithm);
      ParameterStore store;
      store.AddScalar("x", 0.0);  // the minimiser x = 1 lies beyond the wall
      LeastSquaresProblem problem(&store);
      problem.AddTerm(std::make_shared<WalledResidual>(0.5, false), std::vector<std::string>{"x"});
      problem.SetFree("x");
      const SolverSummary summary = NloptOptimizer(algorithm).Solve(problem, SolverOptions());
      CAPTURE(summary.message);
      CHECK(summary.termination == Termination::kFailure);
      CHECK(summary.message.find("NLOPT_FORCED_STOP (-5)") != std::string::npos);
      CHECK(summary.message.find("non-finite residual") != std::string::npos);
      CHECK(summary.TerminationText().rfind("failed: nlopt: ", 0) == 0);
      // Left at the best finite point, inside the wall.
      CHECK(store.Get("x").value[0] <= 0.5);
      CHECK(std::isfinite(problem.Rms()));
      CheckWellFormed(summary, 1.0, problem);
    }
  }
}

TEST_CASE("NloptOptimizer: an exception in a constraint is a failure naming it", "[nlopt]") {
  SECTION("at the start") {
    ParameterStore store;
    store.AddScalar("x", 2.0);
    LeastSquaresProblem problem(&store);
    problem.AddTerm(std::make_shared<WalledResidual>(0.5, true), std::vector<std::string>{"x"});
    problem.SetFree("x");
    SolverSummary summary;
    REQUIRE_NOTHROW(summary = NloptOptimizer("LD_SLSQP").Solve(problem, SolverOptions()));
    CHECK(summary.termination == Termination::kFailure);
    CHECK(summary.message.find("x beyond the wall") != std::string::npos);
    CHECK(store.Get("x").value[0] == 2.0);
  }
  for (const char* algorithm : {"LD_LBFGS", "LN_BOBYQA"}) {
    DYNAMIC_SECTION("on the way, " << algorithm) {
      CAPTURE(algorithm);
      ParameterStore store;
      store.AddScalar("x", 0.0);
      LeastSquaresProblem problem(&store);
      problem.AddTerm(std::make_shared<WalledResidual>(0.5, true), std::vector<std::string>{"x"});
      problem.SetFree("x");
      SolverSummary summary;
      REQUIRE_NOTHROW(summary = NloptOptimizer(algorithm).Solve(problem, SolverOptions()));
      CAPTURE(summary.message);
      CHECK(summary.termination == Termination::kFailure);
      CHECK(summary.message.find("x beyond the wall") != std::string::npos);
      CHECK(store.Get("x").value[0] <= 0.5);
    }
  }
}

// r = x - 1 with x <= 0.7: the minimiser is the bound. NLopt gets the bound in tangent
// coordinates around each round's base; 1e-8 as for the exact problems.
TEST_CASE("NloptOptimizer: a box bound on a Euclidean block holds the minimiser", "[nlopt]") {
  for (const std::string& algorithm : kAlgorithms) {
    CAPTURE(algorithm);
    ParameterStore store;
    ParameterBlock& x = store.AddScalar("x", 0.0);
    x.upper = Eigen::VectorXd::Constant(1, 0.7);
    LeastSquaresProblem problem(&store);
    problem.AddTerm(std::make_shared<WalledResidual>(HUGE_VAL, false),
                    std::vector<std::string>{"x"});
    problem.SetFree("x");
    const SolverSummary summary = NloptOptimizer(algorithm).Solve(problem, SolverOptions());
    CAPTURE(summary.message, summary.evaluations);
    CHECK(summary.converged());
    CHECK(std::abs(store.Get("x").value[0] - 0.7) < 1e-8);
    CHECK(store.Get("x").value[0] <= 0.7);
    CheckWellFormed(summary, 1.0, problem);
  }
}

TEST_CASE("NloptOptimizer: degenerate requests are summaries, not exceptions", "[nlopt]") {
  SECTION("no free parameters") {
    ParameterStore store;
    store.AddScalar("x", 0.0);
    LeastSquaresProblem fixed(&store);
    fixed.AddTerm(std::make_shared<WalledResidual>(0.5, false), std::vector<std::string>{"x"});
    const SolverSummary summary = NloptOptimizer("LD_SLSQP").Solve(fixed, SolverOptions());
    CHECK(summary.termination == Termination::kFailure);
    CHECK(summary.message == "the problem has no free parameters");
  }
  SECTION("no rounds allowed") {
    CurveFit fit;
    BuildCurveFit(fit);
    const Eigen::VectorXd start = fit.store.Get("theta").value;
    SolverOptions options;
    options.max_iterations = 0;
    const SolverSummary summary = NloptOptimizer("LN_SBPLX").Solve(*fit.problem, options);
    CHECK(summary.termination == Termination::kMaxIterations);
    CHECK(summary.TerminationText() == "max-iterations");
    CHECK(summary.rms_history.size() == 1);
    CHECK(fit.store.Get("theta").value == start);
  }
}

}  // namespace pkmcal
