// Optimizer conformance (after OMPL's one harness for every planner): every name the registry
// lists, native and NLopt alike, solves the same problems. Exact-data problems have their
// answer by construction; the noisy one is checked against the Gauss-Newton cost, and the
// Gauss-Newton point itself against a finite-difference gradient of a cost written by hand.
#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/random_stream.h"
#include "pkmcal/plugins/nlopt_optimizer.h"

using namespace pkmcal;
using Catch::Matchers::Contains;
using BlockNames = std::vector<std::string>;

namespace {

OptimizerRegistry MakeRegistry() {
  OptimizerRegistry registry;
  RegisterNativeOptimizers(registry);
  RegisterNloptOptimizers(registry);
  return registry;
}

Eigen::Vector3d RandomUnitVector(RandomStream& random) {
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(random.Gaussian(), random.Gaussian(), random.Gaussian());
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// A store and a problem over it (the problem points into the store).
struct Fixture {
  std::unique_ptr<ParameterStore> store = std::make_unique<ParameterStore>();
  std::unique_ptr<LeastSquaresProblem> problem;
};

// (a) Plane n.x = d through exact points; n on S2, d Euclidean. Points reach the plane through
// random platform poses and a fixed tool point s.
const Eigen::Vector3d kPlaneNormal = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
constexpr double kPlaneOffset = 0.45;

Fixture PlaneFit() {
  Fixture f;
  RandomStream random(401);
  const Eigen::Vector3d s(0.03, -0.02, 0.05);
  // Two in-plane directions, by hand.
  const Eigen::Vector3d u = kPlaneNormal.cross(Eigen::Vector3d::UnitX()).normalized();
  const Eigen::Vector3d v = kPlaneNormal.cross(u);
  f.store->AddUnitVector("n", (kPlaneNormal + Eigen::Vector3d(0.15, 0.1, -0.05)).normalized());
  f.store->AddScalar("d", kPlaneOffset + 0.04);
  f.store->AddEuclidean("s", s);
  f.problem = std::make_unique<LeastSquaresProblem>(f.store.get());
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d point =
        kPlaneOffset * kPlaneNormal + random.Uniform(-0.2, 0.2) * u + random.Uniform(-0.2, 0.2) * v;
    Pose pose;
    pose.rotation =
        Eigen::AngleAxisd(random.Uniform(0.0, 0.5), RandomUnitVector(random)).toRotationMatrix();
    pose.position = point - pose.rotation * s;
    f.problem->AddTerm(std::make_shared<PointOnPlane>(pose), BlockNames{"n", "d", "s"});
  }
  f.problem->SetFree("n");
  f.problem->SetFree("d");
  return f;
}

// (b), (c) A circle's centre c and radius rho from points around it (PlanarPointOnSlidingCircle
// with input 0 is |c - point| - rho; phi is then unused and stays fixed).
const Eigen::Vector2d kCentre(0.12, -0.07);
constexpr double kRadius = 0.3;

std::vector<Eigen::Vector2d> CirclePoints(double noise) {
  RandomStream random(402);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 16; ++i) {
    // Three quarters of the circle: well determined, not symmetric.
    const double angle = -1.0 + 4.7 * i / 15.0;
    const double radius = kRadius + random.Gaussian(noise);
    points.push_back(kCentre + radius * Eigen::Vector2d(std::cos(angle), std::sin(angle)));
  }
  return points;
}

Fixture CircleFit(const std::vector<Eigen::Vector2d>& points) {
  Fixture f;
  f.store->AddEuclidean("c", Eigen::Vector2d(kCentre + Eigen::Vector2d(0.05, 0.04)));
  f.store->AddScalar("phi", 0.0);
  f.store->AddScalar("rho", kRadius - 0.06);
  f.problem = std::make_unique<LeastSquaresProblem>(f.store.get());
  for (const Eigen::Vector2d& p : points) {
    f.problem->AddTerm(std::make_shared<PlanarPointOnSlidingCircle>(p, 0.0),
                       BlockNames{"c", "phi", "rho"});
  }
  f.problem->SetFree("c");
  f.problem->SetFree("rho");
  return f;
}

/// The circle-fit cost 1/2 sum (|c - p| - rho)^2, written out independently of the library.
double CircleCost(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& x) {
  double cost = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const double r = (x.head<2>() - p).norm() - x[2];
    cost += 0.5 * r * r;
  }
  return cost;
}

// (d) A sphere whose radius grows with the input (a prismatic leg): centre A and length L from
// exact points at distance L + q_i, three free blocks' worth of nonlinearity in 3-D.
const Eigen::Vector3d kAnchor(0.1, 0.2, -0.05);
constexpr double kLength = 0.6;

Fixture LegFit() {
  Fixture f;
  RandomStream random(403);
  const Eigen::Vector3d s(0.05, 0.0, -0.02);
  f.store->AddEuclidean("s", s);
  f.store->AddEuclidean("A", Eigen::Vector3d(kAnchor + Eigen::Vector3d(0.03, -0.02, 0.04)));
  f.store->AddScalar("L", kLength + 0.03);
  f.problem = std::make_unique<LeastSquaresProblem>(f.store.get());
  for (int i = 0; i < 24; ++i) {
    const double q = random.Uniform(-0.075, 0.075);
    // Directions over a wide cap above the anchor (up to ~65 degrees off vertical: a narrow
    // cap confounds the anchor's height with the length and makes the problem ill-conditioned).
    const Eigen::Vector3d direction =
        Eigen::Vector3d(random.Uniform(-1.5, 1.5), random.Uniform(-1.5, 1.5), 1.0).normalized();
    const Eigen::Vector3d point = kAnchor + (kLength + q) * direction;
    Pose pose;
    pose.rotation =
        Eigen::AngleAxisd(random.Uniform(0.0, 0.4), RandomUnitVector(random)).toRotationMatrix();
    pose.position = point - pose.rotation * s;
    f.problem->AddTerm(std::make_shared<PointOnGrowingSphere>(pose, q), BlockNames{"s", "A", "L"});
  }
  f.problem->SetFree("A");
  f.problem->SetFree("L");
  return f;
}

// Exact data: every optimizer must land within a micrometre (or microradian) of the
// constructed answer, far below what any instrument measures.
constexpr double kExactTolerance = 1e-6;

SolverOptions Options() {
  SolverOptions options;
  options.max_iterations = 500;
  return options;
}

/// Solves with `name` and checks the summary is well formed; returns it.
SolverSummary SolveAndCheck(const OptimizerRegistry& registry, const std::string& name,
                            LeastSquaresProblem& problem) {
  INFO("optimizer " << name);
  std::unique_ptr<Optimizer> optimizer;
  REQUIRE_NOTHROW(optimizer = registry.Create(name));
  REQUIRE(optimizer);
  CHECK(optimizer->Name() == name);
  std::string why;
  const bool can = optimizer->CanSolve(problem, &why);
  INFO("CanSolve: " << why);
  REQUIRE(can);

  const double start_rms = problem.Rms();
  const SolverOptions options = Options();
  SolverSummary summary;
  REQUIRE_NOTHROW(summary = optimizer->Solve(problem, options));
  INFO("termination " << summary.TerminationText() << ", " << summary.iterations << " iterations, "
                      << summary.evaluations << " evaluations");
  CHECK(summary.optimizer == name);
  CHECK(summary.converged());
  CHECK(summary.TerminationText() == "converged");
  CHECK(summary.evaluations >= 1);
  CHECK(summary.iterations >= 0);
  REQUIRE(!summary.rms_history.empty());
  // At the start, then after each update.
  CHECK(summary.rms_history.size() == static_cast<size_t>(summary.iterations) + 1);
  CHECK(summary.rms_history.front() == Approx(start_rms).epsilon(1e-12));
  const double end_rms = problem.Rms();
  CHECK(summary.final_rms() == Approx(end_rms).epsilon(1e-9).margin(1e-15));
  CHECK(end_rms <= start_rms);
  for (double rms : summary.rms_history) CHECK(std::isfinite(rms));
  if (name == "gauss-newton") {
    for (size_t k = 1; k < summary.rms_history.size(); ++k) {
      CHECK(summary.rms_history[k] <= summary.rms_history[k - 1] * (1.0 + 1e-12) + 1e-15);
    }
  }
  return summary;
}

}  // namespace

TEST_CASE("Optimizers: the registry lists the native optimizers and every name creates one",
          "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  const std::vector<std::string> names = registry.Names();
  CHECK(std::count(names.begin(), names.end(), "gauss-newton") == 1);
  CHECK(std::count(names.begin(), names.end(), "levenberg-marquardt") == 1);
  for (const std::string& name : names) {
    INFO("optimizer " << name);
    CHECK(std::count(names.begin(), names.end(), name) == 1);
    std::unique_ptr<Optimizer> optimizer;
    REQUIRE_NOTHROW(optimizer = registry.Create(name));
    REQUIRE(optimizer);
    CHECK(optimizer->Name() == name);
  }
}

TEST_CASE("Optimizers: an unknown name throws UsageError listing the valid ones", "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  try {
    (void)registry.Create("no-such-optimizer");
    FAIL("no UsageError thrown");
  } catch (const UsageError& error) {
    const std::string message = error.what();
    CHECK_THAT(message, Contains("no-such-optimizer"));
    CHECK_THAT(message, Contains("gauss-newton"));
    CHECK_THAT(message, Contains("levenberg-marquardt"));
  }
}

TEST_CASE("Optimizers: every optimizer fits a plane with its normal on S2 from exact points",
          "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  for (const std::string& name : registry.Names()) {
    INFO("optimizer " << name);
    Fixture f = PlaneFit();
    SolveAndCheck(registry, name, *f.problem);
    const Eigen::Vector3d n = f.store->Get("n").value;
    const double d = f.store->Get("d").value[0];
    CHECK(std::abs(n.norm() - 1.0) < 1e-12);
    CHECK((n - kPlaneNormal).norm() < kExactTolerance);
    CHECK(std::abs(d - kPlaneOffset) < kExactTolerance);
    CHECK(f.problem->Rms() < 1e-8);
    // The fixed block did not move.
    CHECK(f.store->Get("s").value == Eigen::VectorXd(Eigen::Vector3d(0.03, -0.02, 0.05)));
  }
}

TEST_CASE("Optimizers: every optimizer fits a circle's centre and radius to exact points",
          "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  const std::vector<Eigen::Vector2d> points = CirclePoints(0.0);
  for (const std::string& name : registry.Names()) {
    INFO("optimizer " << name);
    Fixture f = CircleFit(points);
    SolveAndCheck(registry, name, *f.problem);
    CHECK((Eigen::Vector2d(f.store->Get("c").value) - kCentre).norm() < kExactTolerance);
    CHECK(std::abs(f.store->Get("rho").value[0] - kRadius) < kExactTolerance);
    CHECK(f.store->Get("phi").value[0] == 0.0);
    CHECK(f.problem->Rms() < 1e-8);
  }
}

TEST_CASE("Optimizers: every optimizer fits a prismatic leg's anchor and length to exact points",
          "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  for (const std::string& name : registry.Names()) {
    INFO("optimizer " << name);
    Fixture f = LegFit();
    SolveAndCheck(registry, name, *f.problem);
    CHECK((Eigen::Vector3d(f.store->Get("A").value) - kAnchor).norm() < kExactTolerance);
    CHECK(std::abs(f.store->Get("L").value[0] - kLength) < kExactTolerance);
    CHECK(f.problem->Rms() < 1e-8);
  }
}

TEST_CASE("Optimizers: with seeded noise every optimizer reaches the Gauss-Newton cost",
          "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  const std::vector<Eigen::Vector2d> points = CirclePoints(0.002);

  // The Gauss-Newton solution, checked as a stationary point of the hand-written cost by
  // central differences.
  Fixture reference = CircleFit(points);
  const SolverSummary gn = GaussNewtonOptimizer().Solve(*reference.problem, Options());
  REQUIRE(gn.converged());
  const Eigen::Vector2d c = reference.store->Get("c").value;
  const Eigen::Vector3d x_gn(c.x(), c.y(), reference.store->Get("rho").value[0]);
  const double cost_gn = CircleCost(points, x_gn);
  REQUIRE(cost_gn > 0.0);
  {
    Eigen::VectorXd r;
    reference.problem->Evaluate(&r, nullptr);
    CHECK(0.5 * r.squaredNorm() == Approx(cost_gn).epsilon(1e-12));
  }
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
    const double gradient = (CircleCost(points, x_gn + e) - CircleCost(points, x_gn - e)) / (2 * h);
    INFO("gradient component " << k << " = " << gradient);
    CHECK(std::abs(gradient) < 1e-9);
  }
  // Its cost is a minimum: no nearby point does better.
  RandomStream random(404);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d step(random.Gaussian(1e-4), random.Gaussian(1e-4), random.Gaussian(1e-4));
    CHECK(CircleCost(points, x_gn + step) >= cost_gn);
  }
  // And it is near the truth (the noise is 2 mm).
  CHECK((x_gn.head<2>() - kCentre).norm() < 5e-3);
  CHECK(std::abs(x_gn[2] - kRadius) < 5e-3);

  for (const std::string& name : registry.Names()) {
    INFO("optimizer " << name);
    Fixture f = CircleFit(points);
    SolveAndCheck(registry, name, *f.problem);
    const Eigen::Vector2d ci = f.store->Get("c").value;
    const Eigen::Vector3d xi(ci.x(), ci.y(), f.store->Get("rho").value[0]);
    const double cost = CircleCost(points, xi);
    INFO("cost " << cost << " vs Gauss-Newton " << cost_gn);
    CHECK(cost <= cost_gn * (1.0 + 1e-6));
    CHECK((xi - x_gn).norm() < 1e-5);
  }
}

TEST_CASE("Optimizers: a problem without free parameters is refused with a reason", "[optimizer]") {
  const OptimizerRegistry registry = MakeRegistry();
  for (const std::string& name : registry.Names()) {
    INFO("optimizer " << name);
    ParameterStore fixed_store;
    fixed_store.AddEuclidean("c", Eigen::Vector2d(kCentre));
    fixed_store.AddScalar("phi", 0.0);
    fixed_store.AddScalar("rho", kRadius);
    LeastSquaresProblem fixed(&fixed_store);
    for (const Eigen::Vector2d& p : CirclePoints(0.0)) {
      fixed.AddTerm(std::make_shared<PlanarPointOnSlidingCircle>(p, 0.0),
                    BlockNames{"c", "phi", "rho"});
    }
    const std::unique_ptr<Optimizer> optimizer = registry.Create(name);
    std::string why;
    CHECK_FALSE(optimizer->CanSolve(fixed, &why));
    CHECK(!why.empty());
    // Solving it anyway does not throw, and leaves the blocks where they were.
    SolverSummary summary;
    CHECK_NOTHROW(summary = optimizer->Solve(fixed, Options()));
    CHECK(fixed_store.Get("rho").value[0] == kRadius);
  }
}
