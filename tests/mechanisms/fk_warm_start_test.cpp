// Forward kinematics warm-started from a hint (SolveForwardKinematicsNear, used by validate and
// by calibrate's post-fit check with each row's measured pose): a hint in another assembly
// mode or far from the model's pose must fall back to the cold start; a near hint must reach
// the cold start's pose (to round-off), assembled, in the working mode, on every row of a grid.
//
// By hand for the nominal 3-PRS at home (sliders 0.30 m up, radial gap 0.314 - 0.2 between
// slider and platform joint, links 0.514 m): a level platform closes at
// z = 0.3 +- sqrt(0.514^2 - 0.114^2), the working mode above the sliders, the mirror below.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/pose_error.h"
#include "support/test_machines.h"

using namespace pkmcal;
using namespace pkmcal::prs3;

namespace {

const double kRise = std::sqrt(0.514 * 0.514 - 0.114 * 0.114);

// Every closure equation of the 3-PRS written out from its geometry: each spherical joint on
// its limb's plane, at the link length from its slider point, and the link reaching upward.
void CheckAssembledUp(const Prs3Mechanism& machine, const Eigen::VectorXd& q, const Pose& pose) {
  for (int i = 0; i < 3; ++i) {
    const Prs3Limb& limb = machine.geometry().limbs[i];
    const Eigen::Vector3d joint = pose.rotation * limb.s + pose.position;
    const Eigen::Vector3d link = joint - limb.Q - q[i] * limb.qhat;
    CHECK(std::abs(limb.n.dot(joint) - limb.d) < 1e-12);
    CHECK(std::abs(link.norm() - limb.l) < 1e-12);
    CHECK(link.dot(limb.qhat) > 0.0);
  }
}

Pose Offset(const Pose& pose, double dp, double dtheta) {
  Vector6d delta;
  delta << dp, -0.5 * dp, 0.7 * dp, dtheta, 0.3 * dtheta, -0.6 * dtheta;
  return RetractPose(pose, delta);
}

}  // namespace

TEST_CASE(
    "Warm-started forward kinematics: a hint in the mirror assembly mode is rejected and the "
    "cold start's working mode returned (catches a guard that takes any converged hint)",
    "[fk][warm]") {
  const Prs3Mechanism nominal(NominalGeometry(testing::NominalDesign()));
  const Eigen::Vector3d q(0, 0, 0);
  Pose below;  // exactly the mirror assembly: level, on the axis, below the sliders
  below.position = {0.0, 0.0, 0.3 - kRise};
  // Newton from there stays there: the warm solve on its own lands in the other mode.
  REQUIRE(SolveForwardKinematicsFrom(nominal, q, below).status ==
          ForwardKinematicsStatus::kOtherAssemblyMode);
  // Even with a trust radius wide enough to take it, the guard refuses that mode.
  WarmStartTrust wide;
  wide.position_m = 10.0;
  wide.rotation_rad = 3.0;
  const ForwardKinematicsResult fk = SolveForwardKinematicsNear(nominal, q, below, wide);
  REQUIRE(fk.converged());
  CHECK_FALSE(fk.warm);
  CHECK(fk.pose.position.z() == Approx(0.3 + kRise).epsilon(1e-12));
  CHECK(fk.pose.position.head<2>().norm() < 1e-12);
  CheckAssembledUp(nominal, q, fk.pose);

  // validate with the mirror pose as the measurement: the row is the working mode, missed by
  // the distance between the two modes, 2 sqrt(0.514^2 - 0.114^2).
  MeasurementSet data;
  data.rows.push_back({"mirror", q, below, {}, 2});
  const ValidationReport report = ValidateModel(nominal, data);
  REQUIRE(report.rows.size() == 1);
  REQUIRE(report.rows[0].converged);
  CHECK(report.rows[0].computed.position.z() == Approx(0.3 + kRise).epsilon(1e-12));
  CHECK(report.rows[0].error.position_m == Approx(2.0 * kRise).epsilon(1e-12));
}

TEST_CASE(
    "Warm-started forward kinematics: the trust radius (catches a guard that takes a far hint, "
    "and one that never warm-starts)",
    "[fk][warm]") {
  const Prs3Mechanism machine(testing::PerturbedGeometry());
  const Eigen::Vector3d q(0.02, -0.03, 0.01);
  const ForwardKinematicsResult cold = SolveForwardKinematics(machine, q);
  REQUIRE(cold.converged());
  const WarmStartTrust trust = MeasuredPoseTrust(machine);
  // 10 % of base radius 0.314 m + platform radius 0.2 m (the perturbed machine: within 1 %).
  CHECK(trust.position_m == Approx(0.1 * 0.514).epsilon(0.01));
  CHECK(trust.rotation_rad == 0.1);
  SECTION("a hint 0.1 mm and 2e-4 rad off: taken, the cold pose to round-off") {
    const ForwardKinematicsResult near =
        SolveForwardKinematicsNear(machine, q, Offset(cold.pose, 1e-4, 2e-4), trust);
    REQUIRE(near.converged());
    CHECK(near.warm);
    CHECK((near.pose.position - cold.pose.position).norm() < 1e-13);
    CHECK((near.pose.rotation - cold.pose.rotation).norm() < 1e-13);
  }
  SECTION("a hint 2 cm and 0.02 rad off (an uncalibrated model's miss): taken, the cold pose") {
    const ForwardKinematicsResult near =
        SolveForwardKinematicsNear(machine, q, Offset(cold.pose, 2e-2, 2e-2), trust);
    REQUIRE(near.converged());
    CHECK(near.warm);
    CHECK((near.pose.position - cold.pose.position).norm() < 1e-13);
    CHECK((near.pose.rotation - cold.pose.rotation).norm() < 1e-13);
  }
  SECTION("a hint 13 cm off (beyond 5 cm): the cold solve, bit for bit") {
    const ForwardKinematicsResult far =
        SolveForwardKinematicsNear(machine, q, Offset(cold.pose, 0.1, 0.0), trust);
    REQUIRE(far.converged());
    CHECK_FALSE(far.warm);
    CHECK(far.pose.position == cold.pose.position);
    CHECK(far.pose.rotation == cold.pose.rotation);
    CHECK(far.iterations == cold.iterations);
  }
  SECTION("a hint 0.23 rad off (beyond 0.1 rad): the cold solve") {
    const ForwardKinematicsResult turned =
        SolveForwardKinematicsNear(machine, q, Offset(cold.pose, 0.0, 0.2), trust);
    REQUIRE(turned.converged());
    CHECK_FALSE(turned.warm);
    CHECK(turned.pose.position == cold.pose.position);
  }
  SECTION("a hint whose rotation matrix is no rotation (scaled by 1 + 1e-6): the cold solve") {
    Pose scaled = Offset(cold.pose, 1e-4, 2e-4);
    scaled.rotation *= 1.0 + 1e-6;
    const ForwardKinematicsResult fk = SolveForwardKinematicsNear(machine, q, scaled, trust);
    REQUIRE(fk.converged());
    CHECK_FALSE(fk.warm);
    CHECK(fk.pose.position == cold.pose.position);
  }
  SECTION("a non-finite hint: the cold solve") {
    Pose nan = cold.pose;
    nan.position.x() = std::nan("");
    const ForwardKinematicsResult fk = SolveForwardKinematicsNear(machine, q, nan, trust);
    REQUIRE(fk.converged());
    CHECK_FALSE(fk.warm);
  }
}

TEST_CASE(
    "validate with warm starts on the 216-pose grid: every row assembled in the working mode, "
    "the cold pose to round-off, the known measurement offset as its error, independent of "
    "row order",
    "[fk][warm]") {
  const Prs3Mechanism machine(testing::PerturbedGeometry());
  MeasurementSet data;
  std::vector<Pose> cold_poses;
  const double dp = 5e-5;  // |(1, -0.5, 0.7)| dp: the position error of every row
  for (const Eigen::VectorXd& q : testing::SeedGrid()) {
    const ForwardKinematicsResult cold = SolveForwardKinematics(machine, q);
    REQUIRE(cold.converged());
    cold_poses.push_back(cold.pose);
    data.rows.push_back({std::to_string(data.rows.size()), q, Offset(cold.pose, dp, 1e-4), {}, 0});
  }
  const ValidationReport report = ValidateModel(machine, data);
  REQUIRE(report.fk_failures == 0);
  REQUIRE(report.rows.size() == data.rows.size());
  const double expected = dp * std::sqrt(1.0 + 0.25 + 0.49);
  for (size_t i = 0; i < data.rows.size(); ++i) {
    CAPTURE(i);
    const RowValidation& row = report.rows[i];
    REQUIRE(row.converged);
    CheckAssembledUp(machine, data.rows[i].inputs, row.computed);
    CHECK((row.computed.position - cold_poses[i].position).norm() < 1e-13);
    CHECK((row.computed.rotation - cold_poses[i].rotation).norm() < 1e-13);
    CHECK(row.error.position_m == Approx(expected).epsilon(1e-8));
    CHECK(row.error.orientation_rad == Approx(1e-4 * std::sqrt(1.0 + 0.09 + 0.36)).epsilon(1e-8));
  }
  // Each row's start is its own measurement: reversing the rows changes no bit of any row.
  MeasurementSet reversed = data;
  std::reverse(reversed.rows.begin(), reversed.rows.end());
  const ValidationReport back = ValidateModel(machine, reversed);
  for (size_t i = 0; i < data.rows.size(); ++i) {
    const RowValidation& a = report.rows[i];
    const RowValidation& b = back.rows[data.rows.size() - 1 - i];
    CHECK(a.computed.position == b.computed.position);
    CHECK(a.computed.rotation == b.computed.rotation);
  }
}
