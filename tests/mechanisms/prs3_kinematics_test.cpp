#include <catch2/catch.hpp>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/mechanisms/prs3/prs3_inverse_kinematics.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;
using namespace pkmcal::prs3;

namespace {

Prs3Mechanism Nominal() { return Prs3Mechanism(NominalGeometry(testing::NominalDesign())); }
Prs3Mechanism Perturbed() { return Prs3Mechanism(testing::PerturbedGeometry()); }

double PoseDistance(const Pose& a, const Pose& b) {
  return std::max((a.position - b.position).norm(), RotationAngleBetween(a.rotation, b.rotation));
}

}  // namespace

TEST_CASE("3-PRS FK reproduces the contract's reference poses (independent implementation)") {
  const Prs3Mechanism machine = Nominal();
  struct Reference {
    Eigen::Vector3d q, p;
    Eigen::Vector4d quaternion;
  };
  const Reference references[] = {{{0, 0, 0}, {0, 0, 0.801198563446}, {1, 0, 0, 0}},
                                  {{0.075, -0.075, 0.015},
                                   {-0.002021222904, -0.010432653436, 0.803422397918},
                                   {0.973070794591, -0.146675005014, -0.177819210484, 0}}};
  for (const Reference& r : references) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, r.q);
    REQUIRE(fk.converged());
    CHECK((fk.pose.position - r.p).lpNorm<Eigen::Infinity>() <= 1e-10);
    CHECK((QuaternionFromRotation(fk.pose.rotation) - r.quaternion).lpNorm<Eigen::Infinity>() <=
          1e-10);
  }
}

TEST_CASE("3-PRS IK(FK(q)) = q over the seed's 216 configurations, nominal and perturbed") {
  for (const Prs3Mechanism& machine : {Nominal(), Perturbed()}) {
    double worst = 0.0;
    int max_iterations = 0;
    for (const Eigen::VectorXd& q : testing::SeedGrid()) {
      const ForwardKinematicsResult fk = SolveForwardKinematics(machine, q);
      REQUIRE(fk.converged());
      max_iterations = std::max(max_iterations, fk.iterations);
      const InverseKinematicsResult ik = machine.InverseKinematics(fk.pose);
      REQUIRE(ik.ok);
      worst = std::max(worst, (ik.inputs - q).lpNorm<Eigen::Infinity>());
    }
    CHECK(worst <= 1e-12);
    CHECK(max_iterations <= 8);
  }
}

TEST_CASE("3-PRS FK(IK(alpha, beta, z)) reproduces the pose over a workspace grid") {
  for (const Prs3Mechanism& machine : {Nominal(), Perturbed()}) {
    double worst_pose = 0.0, worst_plane = 0.0;
    for (double alpha = -0.45; alpha <= 0.451; alpha += 0.15) {
      for (double beta = -0.45; beta <= 0.451; beta += 0.15) {
        for (double z = 0.76; z <= 0.841; z += 0.02) {
          std::string why;
          const std::optional<Pose> pose =
              machine.CompletePose(Eigen::Vector3d(alpha, beta, z), &why);
          REQUIRE(pose);
          const InverseKinematicsResult ik = machine.InverseKinematics(*pose);
          REQUIRE(ik.ok);
          Vector6d c;
          machine.EvaluateClosure(ik.inputs, *pose, &c);
          worst_plane = std::max(worst_plane, c.lpNorm<Eigen::Infinity>());
          const ForwardKinematicsResult fk = SolveForwardKinematics(machine, ik.inputs);
          REQUIRE(fk.converged());
          worst_pose = std::max(worst_pose, PoseDistance(fk.pose, *pose));
        }
      }
    }
    CAPTURE(worst_plane, worst_pose);
    CHECK(worst_plane <= 1e-14);  // the completed pose satisfies every closure equation
    CHECK(worst_pose <= 1e-12);
  }
}

TEST_CASE("3-PRS closed-form nominal IK (Eqs. 5-7) equals the identified-form IK (Eqs. 17-21)") {
  const Prs3Design design = testing::NominalDesign();
  const Prs3Geometry geometry = NominalGeometry(design);
  double worst = 0.0;
  for (double alpha = -0.5; alpha <= 0.501; alpha += 0.1) {
    for (double beta = -0.5; beta <= 0.501; beta += 0.1) {
      for (double z = 0.74; z <= 0.861; z += 0.03) {
        const NominalInverseKinematicsResult closed =
            NominalInverseKinematics(design, alpha, beta, z);
        REQUIRE(closed.ok);
        std::string why;
        const std::optional<Pose> pose = ParasiticMotion(geometry, alpha, beta, z, &why);
        REQUIRE(pose);
        const InverseKinematicsResult general = SliderInputs(geometry, *pose);
        REQUIRE(general.ok);
        worst = std::max({worst, PoseDistance(closed.pose, *pose),
                          (closed.inputs - general.inputs).lpNorm<Eigen::Infinity>()});
      }
    }
  }
  CHECK(worst <= 1e-12);
}

TEST_CASE("3-PRS nominal parasitic motion: gamma = atan(-sin a sin b / (cos a + cos b))") {
  // Eq. (5), derived by hand: with all planes through the z axis, the parasitic rotation
  // depends on alpha and beta only.
  const Prs3Mechanism machine = Nominal();
  for (double alpha : {-0.3, 0.1, 0.4}) {
    for (double beta : {-0.2, 0.25}) {
      std::string why;
      const Pose pose = *machine.CompletePose(Eigen::Vector3d(alpha, beta, 0.8), &why);
      const EulerUVW angles = EulerUVWFromRotation(pose.rotation);
      CHECK(angles[2] == Approx(std::atan(-std::sin(alpha) * std::sin(beta) /
                                          (std::cos(alpha) + std::cos(beta))))
                             .margin(1e-15));
      CHECK(angles[0] == Approx(alpha).margin(1e-15));
      CHECK(angles[1] == Approx(beta).margin(1e-15));
    }
  }
}

TEST_CASE("3-PRS closure Jacobians match central finite differences") {
  const Prs3Mechanism machine = Perturbed();
  const Eigen::Vector3d q(0.03, -0.05, 0.06);
  const ForwardKinematicsResult fk = SolveForwardKinematics(machine, q);
  REQUIRE(fk.converged());
  Pose pose = RetractPose(fk.pose, (Vector6d() << 1e-3, -2e-3, 1e-3, 0.01, -0.02, 0.03).finished());
  Vector6d c;
  Matrix6d J_pose;
  Eigen::MatrixXd J_q;
  machine.EvaluateClosure(q, pose, &c, {&J_pose, &J_q});
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vector6d delta = Vector6d::Zero();
    delta[k] = h;
    Vector6d plus, minus;
    machine.EvaluateClosure(q, RetractPose(pose, delta), &plus);
    machine.EvaluateClosure(q, RetractPose(pose, -delta), &minus);
    CHECK(((plus - minus) / (2 * h) - J_pose.col(k)).norm() < 1e-8);
  }
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d dq = Eigen::Vector3d::Zero();
    dq[k] = h;
    Vector6d plus, minus;
    machine.EvaluateClosure(q + dq, pose, &plus);
    machine.EvaluateClosure(q - dq, pose, &minus);
    CHECK(((plus - minus) / (2 * h) - J_q.col(k)).norm() < 1e-8);
  }
}

TEST_CASE("3-PRS FK Jacobian matches central finite differences of FK") {
  for (const Prs3Mechanism& machine : {Nominal(), Perturbed()}) {
    for (const Eigen::Vector3d& q :
         {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.075, -0.075, 0.015),
          Eigen::Vector3d(-0.06, 0.02, 0.07)}) {
      const ForwardKinematicsResult fk = SolveForwardKinematics(machine, q);
      REQUIRE(fk.converged());
      const std::optional<Eigen::MatrixXd> J = ForwardKinematicsJacobian(machine, q, fk.pose);
      REQUIRE(J);
      const double h = 1e-6;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dq = Eigen::Vector3d::Zero();
        dq[k] = h;
        const Pose plus = SolveForwardKinematics(machine, q + dq).pose;
        const Pose minus = SolveForwardKinematics(machine, q - dq).pose;
        const Vector6d numeric = PoseDifference(minus, plus) / (2 * h);
        CHECK((numeric - J->col(k)).norm() < 1e-7 * std::max(1.0, J->col(k).norm()));
      }
    }
  }
}

TEST_CASE("3-PRS FK stays in the working assembly mode and reports unreachable inputs") {
  const Prs3Mechanism machine = Nominal();
  const ForwardKinematicsResult fk =
      SolveForwardKinematics(machine, Eigen::Vector3d(0.075, -0.075, 0.075));
  REQUIRE(fk.converged());
  CHECK(machine.InWorkingAssemblyMode(Eigen::Vector3d(0.075, -0.075, 0.075), fk.pose));
  CHECK(fk.pose.rotation(2, 2) > 0.5);  // the platform faces up
  // Sliders 1.5 m apart cannot be spanned by 0.514 m links: a result, not a crash.
  const ForwardKinematicsResult far =
      SolveForwardKinematics(machine, Eigen::Vector3d(1.0, -0.5, 0.0));
  CHECK_FALSE(far.converged());
  CHECK_FALSE(far.Describe().empty());
  // An unreachable pose for IK names the limb.
  Pose high;
  high.position = {0.9, 0, 0.8};  // joint 1 is 0.79 m from its slider axis: l = 0.514
  const InverseKinematicsResult ik = machine.InverseKinematics(high);
  CHECK_FALSE(ik.ok);
  CHECK(ik.failure.find("limb 1") != std::string::npos);
}

TEST_CASE("3-PRS ReExpressed: the same machine seen in other frames") {
  const Prs3Mechanism machine = Perturbed();
  Pose base, tool;
  base.rotation = RotationFromEulerUVW(0.003, -0.002, 0.01);
  base.position = {0.002, -0.001, 0.003};
  tool.rotation = RotationFromEulerUVW(0.001, 0.002, -0.01);
  tool.position = {0.001, 0.002, 0.024};
  const std::unique_ptr<Mechanism> moved = machine.ReExpressed(base, tool);
  for (const Eigen::Vector3d& q :
       {Eigen::Vector3d(0.01, 0.02, -0.03), Eigen::Vector3d(-0.07, 0.07, 0)}) {
    const Pose original = SolveForwardKinematics(machine, q).pose;
    const ForwardKinematicsResult fk = SolveForwardKinematics(*moved, q);
    REQUIRE(fk.converged());
    const double distance = PoseDistance(fk.pose, base.Inverse() * original * tool);
    CAPTURE(distance);
    CHECK(distance < 1e-13);
  }
}
