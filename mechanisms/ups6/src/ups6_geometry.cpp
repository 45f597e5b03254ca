#include "pkmcal/mechanisms/ups6/ups6_geometry.h"

#include <fmt/format.h>

#include <cmath>

namespace pkmcal::ups6 {

double BaseJointAngle(const Ups6Design& design, int leg_index) {
  const int m = leg_index / 2;  // floor((k - 1) / 2) for k = leg_index + 1
  const double centre = m * 2.0 * M_PI / 3.0;
  return leg_index % 2 == 0 ? centre - design.base_half_angle : centre + design.base_half_angle;
}

double PlatformJointAngle(const Ups6Design& design, int leg_index) {
  const int m = leg_index / 2;
  const double centre = m * 2.0 * M_PI / 3.0;
  const double offset = M_PI / 3.0 - design.platform_half_angle;
  return leg_index % 2 == 0 ? centre - offset : centre + offset;
}

Pose HomePose(const Ups6Design& design) {
  Pose home;
  home.position = {0.0, 0.0, design.home_height};
  return home;
}

Ups6Geometry NominalGeometry(const Ups6Design& design) {
  const Pose home = HomePose(design);
  Ups6Geometry geometry;
  for (int k = 0; k < 6; ++k) {
    Ups6Leg& leg = geometry.legs[k];
    const double beta = BaseJointAngle(design, k), tau = PlatformJointAngle(design, k);
    leg.a = design.base_radius * Eigen::Vector3d(std::cos(beta), std::sin(beta), 0.0);
    leg.b = design.platform_radius * Eigen::Vector3d(std::cos(tau), std::sin(tau), 0.0);
    leg.L = (home.Apply(leg.b) - leg.a).norm();
  }
  return geometry;
}

Eigen::Vector3d BaseNormal(const Ups6Geometry& geometry) {
  const auto& l = geometry.legs;
  return (l[2].a - l[0].a).cross(l[4].a - l[0].a).normalized();
}

Eigen::Vector3d PlatformNormal(const Ups6Geometry& geometry) {
  const auto& l = geometry.legs;
  return (l[2].b - l[0].b).cross(l[4].b - l[0].b).normalized();
}

namespace {

double HalfAngle(const ModelNode& node, const char* key) {
  const ModelNode value = node.Child(key);
  const double x = value.AsNumber();
  if (!(x >= 0.0 && x < M_PI / 3.0)) {
    value.Fail(
        fmt::format("must be in [0, pi/3) radians (a pair's joints may not reach the "
                    "neighbouring pair's), is {}",
                    x));
  }
  return x;
}

}  // namespace

Ups6Design ReadDesign(const ModelNode& nominal) {
  Ups6Design design;
  design.base_radius = nominal.PositiveNumber("base_radius");
  design.base_half_angle = HalfAngle(nominal, "base_half_angle");
  design.platform_radius = nominal.PositiveNumber("platform_radius");
  design.platform_half_angle = HalfAngle(nominal, "platform_half_angle");
  design.home_height = nominal.PositiveNumber("home_height");
  return design;
}

void WriteDesign(const Ups6Design& design, ModelWriter& nominal) {
  nominal.Set("base_radius", design.base_radius);
  nominal.Set("base_half_angle", design.base_half_angle);
  nominal.Set("platform_radius", design.platform_radius);
  nominal.Set("platform_half_angle", design.platform_half_angle);
  nominal.Set("home_height", design.home_height);
}

Ups6Geometry ReadGeometry(const ModelNode& identified) {
  const ModelNode legs = identified.Child("legs");
  if (legs.Size() != 6) legs.Fail(fmt::format("the 6-UPS has 6 legs, found {}", legs.Size()));
  Ups6Geometry geometry;
  for (int k = 0; k < 6; ++k) {
    const ModelNode node = legs.Element(k);
    Ups6Leg& leg = geometry.legs[k];
    leg.a = node.Vector3("a");
    leg.b = node.Vector3("b");
    leg.L = node.PositiveNumber("L");
  }
  // The upward normals fix the working assembly mode; collinear joints have none.
  const auto& l = geometry.legs;
  if (!((l[2].a - l[0].a).cross(l[4].a - l[0].a).norm() > 1e-9)) {
    legs.Fail("the base joints a of legs 1, 3, 5 are collinear: the base has no plane");
  }
  if (!((l[2].b - l[0].b).cross(l[4].b - l[0].b).norm() > 1e-9)) {
    legs.Fail("the platform joints b of legs 1, 3, 5 are collinear: the platform has no plane");
  }
  return geometry;
}

void WriteGeometry(const Ups6Geometry& geometry, ModelWriter& identified) {
  for (const Ups6Leg& leg : geometry.legs) {
    ModelWriter node;
    node.Set("a", leg.a);
    node.Set("b", leg.b);
    node.Set("L", leg.L);
    identified.Append("legs", std::move(node));
  }
}

Ups6Geometry PerturbGeometry(const Ups6Geometry& geometry, double scale, RandomStream& random) {
  auto uniform = [&random](double size) { return random.Uniform(-size, size); };
  auto jitter = [&uniform](double size) {
    return Eigen::Vector3d(uniform(size), uniform(size), uniform(size));
  };
  Ups6Geometry perturbed = geometry;
  for (Ups6Leg& leg : perturbed.legs) {
    leg.a += jitter(scale);
    leg.b += jitter(scale / 2);
    leg.L += uniform(scale / 2);
  }
  return perturbed;
}

Ups6Geometry ReExpressGeometry(const Ups6Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame) {
  const Pose base_inverse = base_frame.Inverse();
  const Pose tool_inverse = tool_frame.Inverse();
  Ups6Geometry result = geometry;
  for (Ups6Leg& leg : result.legs) {
    leg.a = base_inverse.Apply(leg.a);
    leg.b = tool_inverse.Apply(leg.b);
  }
  return result;
}

}  // namespace pkmcal::ups6
