// Benchmarks (hidden from ctest): ./pkmcal_tests "[!benchmark]"
#include <catch2/catch.hpp>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

TEST_CASE("3-PRS kinematics benchmarks", "[!benchmark]") {
  const prs3::Prs3Mechanism machine(testing::PerturbedGeometry());
  const Eigen::VectorXd q = Eigen::Vector3d(0.075, -0.075, 0.015);
  const Pose pose = SolveForwardKinematics(machine, q).pose;
  BENCHMARK("FK: one Newton solve from the initial guess") {
    return SolveForwardKinematics(machine, q);
  };
  BENCHMARK("IK: slider inputs of one pose (Eq. 21)") { return machine.InverseKinematics(pose); };
  BENCHMARK("IK: parasitic motion and inputs from (alpha, beta, z)") {
    std::string why;
    return machine.InverseKinematics(
        *machine.CompletePose(machine.IndependentCoordinatesOf(pose), &why));
  };
}
