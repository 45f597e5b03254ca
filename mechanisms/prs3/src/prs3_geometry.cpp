#include "pkmcal/mechanisms/prs3/prs3_geometry.h"

#include <fmt/format.h>

#include <cmath>

#include "pkmcal/framework/pose.h"

namespace pkmcal::prs3 {

Eigen::Vector3d RadialAxis(int limb_index) {
  const double theta = 2.0 * limb_index * M_PI / 3.0;
  return {std::cos(theta), std::sin(theta), 0.0};
}

Eigen::Vector3d RevoluteAxis(int limb_index) {
  const double theta = 2.0 * limb_index * M_PI / 3.0;
  return {-std::sin(theta), std::cos(theta), 0.0};
}

Prs3Geometry NominalGeometry(const Prs3Design& design) {
  Prs3Geometry geometry;
  for (int i = 0; i < 3; ++i) {
    Prs3Limb& limb = geometry.limbs[i];
    limb.n = RevoluteAxis(i);
    limb.d = 0.0;
    limb.s = design.platform_radius * RadialAxis(i);
    limb.Q = design.base_radius * RadialAxis(i) + design.home_height * Eigen::Vector3d::UnitZ();
    limb.qhat = Eigen::Vector3d::UnitZ();
    limb.l = design.link_length;
  }
  return geometry;
}

Prs3Design ReadDesign(const ModelNode& nominal) {
  Prs3Design design;
  design.base_radius = nominal.PositiveNumber("base_radius");
  design.platform_radius = nominal.PositiveNumber("platform_radius");
  design.link_length = nominal.PositiveNumber("link_length");
  design.home_height = nominal.Number("home_height");
  if (!(design.link_length > std::abs(design.base_radius - design.platform_radius))) {
    nominal.Child("link_length")
        .Fail(fmt::format("a link of {} m cannot span the {} m between slider and joint",
                          design.link_length,
                          std::abs(design.base_radius - design.platform_radius)));
  }
  return design;
}

void WriteDesign(const Prs3Design& design, ModelWriter& nominal) {
  nominal.Set("base_radius", design.base_radius);
  nominal.Set("platform_radius", design.platform_radius);
  nominal.Set("link_length", design.link_length);
  nominal.Set("home_height", design.home_height);
}

Prs3Geometry ReadGeometry(const ModelNode& identified) {
  const ModelNode limbs = identified.Child("limbs");
  if (limbs.Size() != 3) {
    limbs.Fail(fmt::format("the 3-PRS has 3 limbs, found {}", limbs.Size()));
  }
  Prs3Geometry geometry;
  for (int i = 0; i < 3; ++i) {
    const ModelNode node = limbs.Element(i);
    Prs3Limb& limb = geometry.limbs[i];
    limb.n = node.UnitVector3("n");
    limb.d = node.Number("d");
    limb.s = node.Vector3("s");
    limb.Q = node.Vector3("Q");
    limb.qhat = node.UnitVector3("qhat");
    limb.l = node.PositiveNumber("l");
    if (std::abs(limb.n.dot(limb.qhat)) > 0.5) {
      node.Child("qhat").Fail(
          fmt::format("the slider direction is far out of the limb plane (n.qhat = {:.3g})",
                      limb.n.dot(limb.qhat)));
    }
  }
  return geometry;
}

void WriteGeometry(const Prs3Geometry& geometry, ModelWriter& identified) {
  for (const Prs3Limb& limb : geometry.limbs) {
    ModelWriter node;
    node.Set("n", limb.n);
    node.Set("d", limb.d);
    node.Set("s", limb.s);
    node.Set("Q", limb.Q);
    node.Set("qhat", limb.qhat);
    node.Set("l", limb.l);
    identified.Append("limbs", std::move(node));
  }
}

Prs3Geometry PerturbGeometry(const Prs3Geometry& geometry, double scale, RandomStream& random) {
  const double angle = scale / 0.3;
  auto uniform = [&random](double size) { return random.Uniform(-size, size); };
  Prs3Geometry perturbed = geometry;
  for (Prs3Limb& limb : perturbed.limbs) {
    const Eigen::Vector3d along = (limb.qhat - limb.qhat.dot(limb.n) * limb.n).normalized();
    const Eigen::Vector3d across = limb.n.cross(along);
    limb.n = (ExpRotation(uniform(angle) * along + uniform(angle) * across) * limb.n).normalized();
    limb.d += uniform(scale);
    limb.s += Eigen::Vector3d(uniform(scale / 2), uniform(scale / 2), uniform(scale / 2));
    limb.Q += Eigen::Vector3d(uniform(scale), uniform(scale), uniform(scale));
    limb.Q -= (limb.n.dot(limb.Q) - limb.d) * limb.n;  // the revolute point lies in the plane
    const Eigen::Vector3d in_plane = (limb.qhat - limb.qhat.dot(limb.n) * limb.n).normalized();
    limb.qhat = (ExpRotation(uniform(angle) * limb.n) * in_plane).normalized();
    limb.l += uniform(scale / 2);
  }
  return perturbed;
}

Prs3Geometry ReExpressGeometry(const Prs3Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame) {
  const Pose base_inverse = base_frame.Inverse();
  const Pose tool_inverse = tool_frame.Inverse();
  Prs3Geometry result = geometry;
  for (Prs3Limb& limb : result.limbs) {
    // n.x = d with x = Rb x' + pb  <=>  (Rb^T n).x' = d - n.pb
    limb.d -= limb.n.dot(base_frame.position);
    limb.n = base_inverse.rotation * limb.n;
    limb.Q = base_inverse.Apply(limb.Q);
    limb.qhat = base_inverse.rotation * limb.qhat;
    limb.s = tool_inverse.Apply(limb.s);
  }
  return result;
}

}  // namespace pkmcal::prs3
