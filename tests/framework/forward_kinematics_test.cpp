// Forward kinematics' Newton solver and its singularity guard, on a machine whose closure is
// linear in the platform position and rotation vector: c = M [p; phi] - q. J_c_pose = M is
// exact at phi = 0 (the solutions here) and the solution is [p; phi] = M^-1 q.
#include "pkmcal/framework/forward_kinematics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <catch2/catch.hpp>

#include "pkmcal/framework/mechanism.h"

namespace pkmcal {
namespace {

class LinearMachine final : public Mechanism {
 public:
  explicit LinearMachine(const Matrix6d& m) : m_(m) {}
  std::string name() const override { return "linear"; }
  int num_actuators() const override { return 6; }
  void EvaluateClosure(const Eigen::VectorXd& q, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians) const override {
    const Eigen::AngleAxisd turn(pose.rotation);
    Vector6d x;
    x << pose.position, turn.angle() * turn.axis();
    *c = m_ * x - q;
    if (jacobians.J_c_pose) *jacobians.J_c_pose = m_;
    if (jacobians.J_c_inputs) *jacobians.J_c_inputs = -Eigen::MatrixXd::Identity(6, 6);
  }
  Pose InitialGuess(const Eigen::VectorXd&) const override { return Pose(); }
  InverseKinematicsResult InverseKinematics(const Pose&) const override { return {}; }
  void WriteIdentified(ModelWriter&) const override {}
  std::unique_ptr<Mechanism> ReExpressed(const Pose&, const Pose&) const override {
    return nullptr;
  }
  std::unique_ptr<Mechanism> Perturbed(double, RandomStream&) const override { return nullptr; }
  double PlatformRadius() const override { return 1.0; }
  double BaseRadius() const override { return 1.0; }

 private:
  Matrix6d m_;
};

// M = Q diag(sigma) Q^T with an orthogonal Q: its condition number is sigma_max / sigma_min.
Matrix6d WithSingularValues(const Vector6d& sigma) {
  Matrix6d a;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) a(i, j) = std::sin(1.0 + i * 7.0 + j * 3.0);
  }
  const Matrix6d q = Eigen::HouseholderQR<Matrix6d>(a).householderQ();
  return q * sigma.asDiagonal() * q.transpose();
}

// A nonlinear closure, c = M x + k (x .* x) - q with x = [p; phi]: its Jacobian M + 2 k diag(x)
// changes along the way, so steps that reuse an old factorization (chord steps) only
// contract; the solution for q = M x* + k (x* .* x*) is x*.
class QuadraticMachine final : public Mechanism {
 public:
  QuadraticMachine(const Matrix6d& m, double k) : m_(m), k_(k) {}
  std::string name() const override { return "quadratic"; }
  int num_actuators() const override { return 6; }
  void EvaluateClosure(const Eigen::VectorXd& q, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians) const override {
    const Vector6d x = Coordinates(pose);
    *c = m_ * x + k_ * x.cwiseProduct(x) - q;
    // d(phi) of the rotation vector is the retraction's delta only at phi = 0; the solutions
    // here have phi = 0 and the steps near them are tiny, so Newton still converges.
    if (jacobians.J_c_pose) {
      *jacobians.J_c_pose = m_;
      jacobians.J_c_pose->diagonal() += 2.0 * k_ * x;
    }
  }
  static Vector6d Coordinates(const Pose& pose) {
    const Eigen::AngleAxisd turn(pose.rotation);
    Vector6d x;
    x << pose.position, turn.angle() * turn.axis();
    return x;
  }
  Eigen::VectorXd InputsAt(const Vector6d& x) const { return m_ * x + k_ * x.cwiseProduct(x); }
  Pose InitialGuess(const Eigen::VectorXd&) const override { return Pose(); }
  InverseKinematicsResult InverseKinematics(const Pose&) const override { return {}; }
  void WriteIdentified(ModelWriter&) const override {}
  std::unique_ptr<Mechanism> ReExpressed(const Pose&, const Pose&) const override {
    return nullptr;
  }
  std::unique_ptr<Mechanism> Perturbed(double, RandomStream&) const override { return nullptr; }
  double PlatformRadius() const override { return 1.0; }
  double BaseRadius() const override { return 1.0; }

 private:
  Matrix6d m_;
  double k_;
};

}  // namespace

TEST_CASE("Forward kinematics: Newton solves a linear closure in one step", "[fk]") {
  Vector6d sigma;
  sigma << 3.0, 2.0, 1.5, 1.0, 0.5, 0.25;
  const LinearMachine machine(WithSingularValues(sigma));
  Vector6d x;
  x << 0.1, -0.2, 0.3, 0.0, 0.0, 0.0;
  const Eigen::VectorXd q = WithSingularValues(sigma) * x;
  const ForwardKinematicsResult fk = SolveForwardKinematics(machine, q);
  REQUIRE(fk.converged());
  CHECK(fk.iterations == 1);
  CHECK((fk.pose.position - x.head<3>()).norm() < 1e-14);
}

TEST_CASE("Forward kinematics: singular and nearly singular closure Jacobians", "[fk]") {
  Vector6d x;
  x << 0.1, -0.2, 0.3, 0.0, 0.0, 0.0;
  Vector6d sigma;
  SECTION("rank 5: singular") {
    sigma << 3.0, 2.0, 1.5, 1.0, 0.5, 0.0;
    const Matrix6d m = WithSingularValues(sigma);
    const ForwardKinematicsResult fk = SolveForwardKinematics(LinearMachine(m), m * x);
    CHECK(fk.status == ForwardKinematicsStatus::kSingular);
  }
  SECTION("condition 1e17: singular to the guard's 1e-14") {
    sigma << 1.0, 1.0, 1.0, 1.0, 1.0, 1e-17;
    const Matrix6d m = WithSingularValues(sigma);
    const ForwardKinematicsResult fk = SolveForwardKinematics(LinearMachine(m), m * x);
    CHECK(fk.status == ForwardKinematicsStatus::kSingular);
  }
  SECTION("condition 1e13: beyond the cheap bound, regular to the exact estimate, solved") {
    sigma << 1.0, 1.0, 1.0, 1.0, 1.0, 1e-13;
    const Matrix6d m = WithSingularValues(sigma);
    const ForwardKinematicsResult fk = SolveForwardKinematics(LinearMachine(m), m * x);
    INFO(fk.Describe() << " " << fk.residual_norm);
    REQUIRE(fk.converged());
    CHECK(fk.residual_norm <= 1e-10);
  }
  SECTION("condition 1e9: ill-conditioned but regular, solved") {
    sigma << 1.0, 1.0, 1.0, 1.0, 1.0, 1e-9;
    const Matrix6d m = WithSingularValues(sigma);
    const ForwardKinematicsResult fk = SolveForwardKinematics(LinearMachine(m), m * x);
    INFO(fk.Describe() << " " << fk.residual_norm);
    REQUIRE(fk.converged());
    CHECK((fk.pose.position - x.head<3>()).norm() < 1e-6);
  }
}

TEST_CASE("Forward kinematics: chord steps near the solution reach Newton's solution", "[fk]") {
  Vector6d sigma;
  sigma << 3.0, 2.0, 1.5, 1.0, 0.5, 0.25;
  const Matrix6d m = WithSingularValues(sigma);
  Vector6d solution;
  solution << 0.1, -0.2, 0.3, 0.0, 0.0, 0.0;
  // k = 0.2: |2 k x| up to 0.12 against sigma_min 0.25, a strongly nonlinear closure where the
  // first steps from the cold start are large (Newton's) and the last ones chord steps.
  for (const double k : {0.05, 0.2}) {
    const QuadraticMachine machine(m, k);
    const Eigen::VectorXd q = machine.InputsAt(solution);
    for (const double offset : {0.0, 1e-6, 1e-4, 1e-3}) {
      Pose start;  // the cold start's identity for offset 0
      if (offset > 0.0) start.position = solution.head<3>() + Eigen::Vector3d(offset, -offset, 0);
      ForwardKinematicsOptions options;
      options.chord_radius = 1e-3;
      const ForwardKinematicsResult fk = SolveForwardKinematicsFrom(machine, q, start, options);
      INFO("k " << k << ", offset " << offset << ": " << fk.Describe());
      REQUIRE(fk.converged());
      CHECK(fk.residual_norm <= 1e-14);
      CHECK((QuadraticMachine::Coordinates(fk.pose) - solution).lpNorm<Eigen::Infinity>() < 1e-14);
      CHECK(fk.iterations <= 8);
    }
  }
}

}  // namespace pkmcal
