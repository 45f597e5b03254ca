#include "pkmcal/mechanisms/rps3/rps3_geometry.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>

namespace pkmcal::rps3 {

Eigen::Vector3d RadialAxis(int limb_index) {
  const double theta = 2.0 * limb_index * M_PI / 3.0;
  return {std::cos(theta), std::sin(theta), 0.0};
}

Eigen::Vector3d RevoluteAxis(int limb_index) {
  const double theta = 2.0 * limb_index * M_PI / 3.0;
  return {-std::sin(theta), std::cos(theta), 0.0};
}

Rps3Geometry NominalGeometry(const Rps3Design& design) {
  Rps3Geometry geometry;
  for (int i = 0; i < 3; ++i) {
    Rps3Limb& limb = geometry.limbs[i];
    limb.n = RevoluteAxis(i);
    limb.A = design.base_radius * RadialAxis(i);
    limb.s = design.platform_radius * RadialAxis(i);
    limb.L = design.home_leg_length;
  }
  return geometry;
}

Eigen::Vector3d BaseNormal(const Rps3Geometry& geometry) {
  const auto& l = geometry.limbs;
  return (l[1].A - l[0].A).cross(l[2].A - l[0].A).normalized();
}

Eigen::Vector3d PlatformNormal(const Rps3Geometry& geometry) {
  const auto& l = geometry.limbs;
  return (l[1].s - l[0].s).cross(l[2].s - l[0].s).normalized();
}

Rps3Design ReadDesign(const ModelNode& nominal) {
  Rps3Design design;
  design.base_radius = nominal.PositiveNumber("base_radius");
  design.platform_radius = nominal.PositiveNumber("platform_radius");
  design.home_leg_length = nominal.PositiveNumber("home_leg_length");
  const double gap = std::abs(design.base_radius - design.platform_radius);
  if (!(design.home_leg_length > gap)) {
    nominal.Child("home_leg_length")
        .Fail(fmt::format("a leg of {} m cannot span the {} m between base and platform joints",
                          design.home_leg_length, gap));
  }
  return design;
}

void WriteDesign(const Rps3Design& design, ModelWriter& nominal) {
  nominal.Set("base_radius", design.base_radius);
  nominal.Set("platform_radius", design.platform_radius);
  nominal.Set("home_leg_length", design.home_leg_length);
}

Rps3Geometry ReadGeometry(const ModelNode& identified) {
  const ModelNode limbs = identified.Child("limbs");
  if (limbs.Size() != 3) {
    limbs.Fail(fmt::format("the 3-RPS has 3 limbs, found {}", limbs.Size()));
  }
  Rps3Geometry geometry;
  for (int i = 0; i < 3; ++i) {
    const ModelNode node = limbs.Element(i);
    Rps3Limb& limb = geometry.limbs[i];
    limb.n = node.UnitVector3("n");
    limb.A = node.Vector3("A");
    limb.s = node.Vector3("s");
    limb.L = node.PositiveNumber("L");
  }
  // The upward normals fix the working assembly mode; coincident or collinear joints have none.
  const auto& l = geometry.limbs;
  if (!((l[1].A - l[0].A).cross(l[2].A - l[0].A).norm() > 1e-9)) {
    limbs.Fail("the three base joints A are collinear: the base has no plane");
  }
  if (!((l[1].s - l[0].s).cross(l[2].s - l[0].s).norm() > 1e-9)) {
    limbs.Fail("the three platform joints s are collinear: the platform has no plane");
  }
  return geometry;
}

void WriteGeometry(const Rps3Geometry& geometry, ModelWriter& identified) {
  for (const Rps3Limb& limb : geometry.limbs) {
    ModelWriter node;
    node.Set("n", limb.n);
    node.Set("A", limb.A);
    node.Set("s", limb.s);
    node.Set("L", limb.L);
    identified.Append("limbs", std::move(node));
  }
}

Rps3Geometry PerturbGeometry(const Rps3Geometry& geometry, double scale, RandomStream& random) {
  const double angle = scale / 0.3;
  auto uniform = [&random](double size) { return random.Uniform(-size, size); };
  auto jitter = [&uniform](double size) {
    return Eigen::Vector3d(uniform(size), uniform(size), uniform(size));
  };
  const Eigen::Vector3d up = BaseNormal(geometry);
  Rps3Geometry perturbed = geometry;
  for (Rps3Limb& limb : perturbed.limbs) {
    // Two axes orthogonal to n: the leg plane turns about its upward in-plane direction and
    // tilts about the horizontal one.
    const Eigen::Vector3d along = (up - up.dot(limb.n) * limb.n).normalized();
    const Eigen::Vector3d across = limb.n.cross(along);
    limb.n = (ExpRotation(uniform(angle) * along + uniform(angle) * across) * limb.n).normalized();
    limb.A += jitter(scale);
    limb.s += jitter(scale / 2);
    limb.L += uniform(scale / 2);
  }
  return perturbed;
}

Rps3Geometry ReExpressGeometry(const Rps3Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame) {
  const Pose base_inverse = base_frame.Inverse();
  const Pose tool_inverse = tool_frame.Inverse();
  Rps3Geometry result = geometry;
  for (Rps3Limb& limb : result.limbs) {
    limb.n = base_inverse.rotation * limb.n;
    limb.A = base_inverse.Apply(limb.A);
    limb.s = tool_inverse.Apply(limb.s);
  }
  return result;
}

}  // namespace pkmcal::rps3
