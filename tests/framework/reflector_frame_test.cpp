#include "pkmcal/framework/reflector_frame.h"

#include <catch2/catch.hpp>

#include "pkmcal/framework/rotation.h"
#include "pkmcal/framework/simulation.h"

using namespace pkmcal;

namespace {
ReflectorTriangle Apply(const Pose& pose, const ReflectorTriangle& t) {
  return {pose.Apply(t.first), pose.Apply(t.second), pose.Apply(t.third)};
}
}  // namespace

TEST_CASE("FrameFromReflectors (Eq. 23) recovers the pose that placed a canonical triangle") {
  // The canonical triangle's own frame is the identity by construction: centroid at the
  // origin, first point on x, counter-clockwise so (M2-M1)x(M3-M2) is +z.
  const ReflectorTriangle canonical = CanonicalTriangle(0.2);
  std::string why;
  const std::optional<Pose> identity = FrameFromReflectors(canonical, &why);
  REQUIRE(identity);
  CHECK((identity->rotation - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  CHECK(identity->position.norm() < 1e-16);

  Pose placed;
  placed.rotation = RotationFromEulerUVW(0.4, -0.3, 2.0);
  placed.position = {1.0, 2.0, -0.5};
  const std::optional<Pose> frame = FrameFromReflectors(Apply(placed, canonical), &why);
  REQUIRE(frame);
  CHECK((frame->rotation - placed.rotation).norm() < 1e-14);
  CHECK((frame->position - placed.position).norm() < 1e-14);
}

TEST_CASE("FrameFromReflectors: the first axis passes through M1, the third is normal") {
  const ReflectorTriangle t{{1.0, 0.1, 0.0}, {-0.3, 0.7, 0.05}, {-0.4, -0.6, -0.02}};
  std::string why;
  const std::optional<Pose> f = FrameFromReflectors(t, &why);
  REQUIRE(f);
  const Eigen::Vector3d centroid = (t.first + t.second + t.third) / 3.0;
  CHECK((f->position - centroid).norm() < 1e-15);
  CHECK((f->rotation.col(0) - (t.first - centroid).normalized()).norm() < 1e-15);
  CHECK(std::abs(f->rotation.col(2).dot(t.second - t.first)) < 1e-15);
  CHECK(std::abs(f->rotation.col(2).dot(t.third - t.first)) < 1e-15);
  CHECK(f->rotation.determinant() == Approx(1.0));
}

TEST_CASE("FrameFromReflectors refuses coincident and collinear points") {
  std::string why;
  CHECK_FALSE(FrameFromReflectors({{0, 0, 0}, {0, 0, 0}, {1, 0, 0}}, &why));
  CHECK(why.find("coincident") != std::string::npos);
  CHECK_FALSE(FrameFromReflectors({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, &why));
  CHECK(why.find("collinear") != std::string::npos);
  CHECK_FALSE(FrameFromReflectors({{0, 0, 0}, {1, 0, 0}, {2, 1e-9, 0}}, &why));
}

TEST_CASE("RelativePose (Eq. 22) is the tool frame seen from the base frame") {
  Pose base, tool;
  base.rotation = RotationFromEulerUVW(0.1, 0.2, 0.3);
  base.position = {0.5, 1.5, 0.2};
  Pose relative;
  relative.rotation = RotationFromEulerUVW(-0.2, 0.1, 0.05);
  relative.position = {0.01, -0.02, 0.8};
  tool = base * relative;
  const Pose recovered = RelativePose(base, tool);
  CHECK((recovered.rotation - relative.rotation).norm() < 1e-15);
  CHECK((recovered.position - relative.position).norm() < 1e-15);
}
