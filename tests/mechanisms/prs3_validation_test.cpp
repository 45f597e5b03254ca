#include <catch2/catch.hpp>

#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_inverse_kinematics.h"
#include "support/test_machines.h"

using namespace pkmcal;
using namespace pkmcal::prs3;

namespace {

// The nominal machine's pose at inputs q by a second method: Newton on the closed-form
// nominal IK (Eqs. 5-7) over (alpha, beta, z), with a finite-difference Jacobian. It shares
// no code with forward kinematics by closure equations.
Pose NominalPoseByClosedFormIk(const Prs3Design& design, const Eigen::Vector3d& q) {
  Eigen::Vector3d x(0, 0, 0.8);
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector3d r = NominalInverseKinematics(design, x[0], x[1], x[2]).inputs - q;
    if (r.lpNorm<Eigen::Infinity>() < 1e-14) break;
    Eigen::Matrix3d J;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      h[k] = 1e-7;
      J.col(k) = (NominalInverseKinematics(design, x[0] + h[0], x[1] + h[1], x[2] + h[2]).inputs -
                  NominalInverseKinematics(design, x[0] - h[0], x[1] - h[1], x[2] - h[2]).inputs) /
                 2e-7;
    }
    x -= J.inverse() * r;
  }
  return NominalInverseKinematics(design, x[0], x[1], x[2]).pose;
}

}  // namespace

TEST_CASE("Validation: a machine without errors, measured exactly, validates at round-off") {
  const Prs3Mechanism truth(testing::PerturbedGeometry());
  RandomStream random(3);
  const ReflectorLayout layout =
      CoincidentReflectorLayout(truth.PlatformRadius(), truth.BaseRadius());
  const SimulationResult sim =
      SimulateMeasurements(truth, testing::SeedGrid(), layout, 0.0, random);
  REQUIRE(sim.skipped == 0);
  REQUIRE(sim.data.rows.size() == 216);

  SECTION("pose form, through the CSV writer and reader") {
    MeasurementSet poses = sim.data;
    poses.form = MeasurementForm::kPose;
    const MeasurementSet read = ParseMeasurementCsv(FormatMeasurementCsv(poses, {}), "p.csv", 3);
    const ValidationReport report = ValidateModel(truth, read);
    CHECK(report.fk_failures == 0);
    CHECK(report.position->max <= 1e-9);
    CHECK(report.orientation->max <= 1e-9);
    CHECK(report.euler->max <= 1e-9);
  }
  SECTION("points form, frames rebuilt by Eqs. (22)-(23)") {
    MeasurementSet points = sim.data;
    points.form = MeasurementForm::kPoints;
    const MeasurementSet read = ParseMeasurementCsv(FormatMeasurementCsv(points, {}), "m.csv", 3);
    const ValidationReport report = ValidateModel(truth, read);
    CHECK(report.position->max <= 1e-9);
    CHECK(report.orientation->max <= 1e-9);
  }
}

TEST_CASE("Validation: offset reflector frames, and the truth re-expressed in them is exact") {
  const Prs3Mechanism truth(testing::PerturbedGeometry());
  RandomStream random(4);
  const ReflectorLayout layout =
      OffsetReflectorLayout(truth.PlatformRadius(), truth.BaseRadius(), 0.024, random);
  const SimulationResult sim =
      SimulateMeasurements(truth, testing::SeedGrid(), layout, 0.0, random);
  const std::unique_ptr<Mechanism> in_data_frames =
      truth.ReExpressed(BaseReflectorFrame(layout), PlatformReflectorFrame(layout));
  const ValidationReport exact = ValidateModel(*in_data_frames, sim.data);
  CHECK(exact.position->max <= 1e-9);
  CHECK(exact.orientation->max <= 1e-9);
  // The platform reflectors sit 24 mm above the joints: the identified s_i see it (seed
  // Section 4: "identified as about 0.024 m").
  const auto& limbs = static_cast<const Prs3Mechanism&>(*in_data_frames).geometry().limbs;
  for (const Prs3Limb& limb : limbs) CHECK(limb.s.z() == Approx(-0.024).margin(2e-3));
}

TEST_CASE(
    "Validation: a perturbed machine's nominal-model errors are centimetres, as computed "
    "by a second method") {
  const Prs3Mechanism truth(testing::PerturbedGeometry());
  RandomStream random(5);
  const ReflectorLayout layout =
      OffsetReflectorLayout(truth.PlatformRadius(), truth.BaseRadius(), 0.024, random);
  const SimulationResult sim =
      SimulateMeasurements(truth, testing::SeedGrid(), layout, 5e-6, random);
  const Prs3Design design = testing::NominalDesign();
  const Prs3Mechanism nominal(NominalGeometry(design));
  const ValidationReport report = ValidateModel(nominal, sim.data);
  REQUIRE(report.fk_failures == 0);
  // The seed reports 1.64e-2 m and 6.46e-2 rad before calibration on its machine.
  CHECK(report.position->mean > 5e-3);
  CHECK(report.position->mean < 5e-2);
  CHECK(report.orientation->mean > 1e-3);
  for (size_t row : {0u, 57u, 123u, 215u}) {
    const Measurement& m = sim.data.rows[row];
    const Pose second = NominalPoseByClosedFormIk(design, m.inputs);
    const PoseError expected = ComputePoseError(second, m.pose);
    CHECK(report.rows[row].error.position_m == Approx(expected.position_m).epsilon(1e-7));
    CHECK(report.rows[row].error.orientation_rad == Approx(expected.orientation_rad).epsilon(1e-6));
    // And by hand: the position error is the distance between the two points.
    CHECK(report.rows[row].error.position_m ==
          Approx((second.position - m.pose.position).norm()).epsilon(1e-7));
  }
}

TEST_CASE("Validation: rows whose forward kinematics fails are counted, not fatal") {
  const Prs3Mechanism nominal(NominalGeometry(testing::NominalDesign()));
  MeasurementSet data;
  Measurement good, bad;
  good.inputs = Eigen::Vector3d(0, 0, 0);
  good.pose.position = {0, 0, 0.8};
  bad.inputs = Eigen::Vector3d(1.0, -0.6, 0);
  data.rows = {good, bad};
  const ValidationReport report = ValidateModel(nominal, data);
  CHECK(report.poses == 2);
  CHECK(report.fk_failures == 1);
  REQUIRE(report.position);
  CHECK(report.position->mean == Approx(0.001198563446).margin(1e-11));
}
