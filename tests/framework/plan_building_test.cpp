// The plan-building helpers a mechanism plugin uses, and the plane frame of Eq. (12).

#include "pkmcal/framework/plan_building.h"

#include <catch2/catch.hpp>
#include <stdexcept>

#include "pkmcal/constraints/plane_frame.h"

namespace pkmcal {
namespace {

TEST_CASE("ChainBlockName and ChainBlockNames: chains numbered from 1, chain by chain",
          "[plan_building]") {
  CHECK(ChainBlockName("limb", 2, "n") == "limb2.n");
  CHECK(ChainBlockName("leg", 6, "qhat") == "leg6.qhat");
  const std::vector<std::string> expected = {"limb1.n", "limb1.d", "limb2.n", "limb2.d"};
  CHECK(ChainBlockNames("limb", 2, {"n", "d"}) == expected);
  CHECK(ChainBlockNames("leg", 0, {"a"}).empty());
}

TEST_CASE("MeasuredPoses and ActuatorInputs: the columns of the data, in row order",
          "[plan_building]") {
  MeasurementSet data;
  for (int k = 0; k < 3; ++k) {
    Measurement m;
    m.inputs = Eigen::Vector2d(0.01 * k, -0.02 * k);
    m.pose.position = Eigen::Vector3d(k, 2.0 * k, 3.0 * k);
    data.rows.push_back(m);
  }
  const PoseSeries poses = MeasuredPoses(data);
  REQUIRE(poses.size() == 3);
  CHECK(poses[2].position == Eigen::Vector3d(2.0, 4.0, 6.0));
  // A view of the rows, not a copy: the constraints of every limb share one set of poses.
  for (size_t k = 0; k < 3; ++k) CHECK(&poses[k] == &data.rows[k].pose);
  size_t visited = 0;
  for (const Pose& pose : poses) CHECK(&pose == &data.rows[visited++].pose);
  CHECK(visited == 3);
  // A series of its own poses keeps them when the vector it came from is gone.
  PoseSeries own;
  {
    std::vector<Pose> poses_of_own(2);
    poses_of_own[1].position = Eigen::Vector3d(7.0, 8.0, 9.0);
    own = poses_of_own;
  }
  REQUIRE(own.size() == 2);
  CHECK(own[1].position == Eigen::Vector3d(7.0, 8.0, 9.0));
  CHECK(ActuatorInputs(data, 1) == std::vector<double>{0.0, 0.01, 0.02});
  CHECK(ActuatorInputs(data, 2) == std::vector<double>{-0.0, -0.02, -0.04});
}

TEST_CASE(
    "BlocksNamed, ScalarValue, Vector3Value: lookups, and a block of the wrong size is "
    "refused",
    "[plan_building]") {
  ParameterStore store;
  store.AddScalar("limb1.d", 0.25);
  store.AddEuclidean("limb1.s", Eigen::Vector3d(1.0, 2.0, 3.0));
  const std::vector<ParameterBlock*> blocks = BlocksNamed(store, {"limb1.s", "limb1.d"});
  REQUIRE(blocks.size() == 2);
  CHECK(blocks[0] == &store.Get("limb1.s"));
  CHECK(blocks[1] == &store.Get("limb1.d"));
  CHECK(ScalarValue(store, "limb1.d") == 0.25);
  CHECK(Vector3Value(store, "limb1.s") == Eigen::Vector3d(1.0, 2.0, 3.0));
  CHECK_THROWS_AS(ScalarValue(store, "limb1.s"), std::invalid_argument);
  CHECK_THROWS_AS(Vector3Value(store, "limb1.d"), std::invalid_argument);
}

TEST_CASE("PlaneFrame: an orthonormal frame on the plane, x towards the projected point",
          "[plan_building]") {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.4, 0.866).normalized();
  const double d = 0.7;
  const Eigen::Vector3d toward(0.5, 0.2, -0.1);
  const Pose frame = PlaneFrame(n, d, toward);
  CHECK((frame.rotation.transpose() * frame.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  CHECK(frame.rotation.determinant() == Approx(1.0).margin(1e-15));
  CHECK((frame.rotation.col(2) - n).norm() < 1e-15);
  // The origin and every in-plane combination of x and y satisfy n.p = d.
  CHECK(n.dot(frame.Apply(Eigen::Vector3d(0.0, 0.0, 0.0))) == Approx(d).margin(1e-15));
  CHECK(n.dot(frame.Apply(Eigen::Vector3d(0.3, -1.2, 0.0))) == Approx(d).margin(1e-15));
  // The projection of `toward` lies on the positive x axis: planar y = 0, x > 0.
  const Eigen::Vector3d projected = toward - (n.dot(toward) - d) * n;
  const Eigen::Vector3d local = frame.Inverse().Apply(projected);
  CHECK(std::abs(local.z()) < 1e-15);
  CHECK(std::abs(local.y()) < 1e-15);
  CHECK(local.x() > 0.0);
  // A point on the normal through the origin: still a right-handed frame on the plane.
  const Pose degenerate = PlaneFrame(n, d, 2.0 * n);
  CHECK(
      (degenerate.rotation.transpose() * degenerate.rotation - Eigen::Matrix3d::Identity()).norm() <
      1e-15);
  CHECK((degenerate.rotation.col(2) - n).norm() < 1e-15);
}

}  // namespace
}  // namespace pkmcal
