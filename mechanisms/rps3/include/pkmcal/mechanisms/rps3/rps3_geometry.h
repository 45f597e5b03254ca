#pragma once
// The 3-RPS geometry: the nominal design (contract section 2) and the identified form, per
// limb i = 1..3 (index 0..2 in code):
//   revolute axis n (unit) in {S}; the leg moves in the plane {x : n.x = n.A}
//   axis point A in {S}: where the leg meets the axis (it lies in the leg's plane)
//   spherical joint s in {T}
//   leg length L at input 0
// Closure at inputs q and pose (R, p):  n.(R s + p - A) = 0  and  |R s + p - A| = L + q.
// The nominal machine is the special case n = v_i, A = r_b u_i, s = r_p u_i, L = home_leg_length,
// so one kinematics code path serves nominal and identified machines. There is no separate plane
// offset: d = n.A, so every geometry keeps A in its leg's plane by construction.

#include <Eigen/Core>
#include <array>

#include "pkmcal/framework/model_node.h"
#include "pkmcal/framework/model_writer.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal::rps3 {

/// The design parameters of model files' "nominal" (metres).
struct Rps3Design {
  double base_radius = 0.30;      ///< |O A_i|: the revolute joints' distance from O
  double platform_radius = 0.15;  ///< |P S_i| on the platform
  double home_leg_length = 0.50;  ///< |S_i - A_i| at input 0
};

struct Rps3Limb {
  Eigen::Vector3d n;  ///< unit revolute axis, the normal of the leg's plane, in {S}
  Eigen::Vector3d A;  ///< the axis point in the leg's plane, in {S} (m)
  Eigen::Vector3d s;  ///< spherical joint in {T} (m)
  double L = 0.0;     ///< leg length at input 0 (m)

  /// The plane's offset d in {x : n.x = d}.
  double d() const { return n.dot(A); }
};

struct Rps3Geometry {
  std::array<Rps3Limb, 3> limbs;
};

/// u_i = [cos th_i, sin th_i, 0], th_i = 2 i pi / 3 for limb index i = 0..2.
Eigen::Vector3d RadialAxis(int limb_index);
/// v_i = [-sin th_i, cos th_i, 0]: the nominal revolute axis.
Eigen::Vector3d RevoluteAxis(int limb_index);

/// The identified form of the nominal machine.
Rps3Geometry NominalGeometry(const Rps3Design& design);

/// The upward unit normal of the base: of the triangle A_1 A_2 A_3 (counter-clockwise seen from
/// above by the limb numbering), so it does not depend on how {S} is turned.
Eigen::Vector3d BaseNormal(const Rps3Geometry& geometry);
/// The platform's upward unit normal in {T}: of the triangle s_1 s_2 s_3.
Eigen::Vector3d PlatformNormal(const Rps3Geometry& geometry);

/// Reads and checks "nominal" (positive radii and leg length, a leg that spans the radial gap).
Rps3Design ReadDesign(const ModelNode& nominal);
void WriteDesign(const Rps3Design& design, ModelWriter& nominal);
/// Reads and checks "identified": exactly 3 limbs, unit n (normalised when within 1e-6),
/// positive L.
Rps3Geometry ReadGeometry(const ModelNode& identified);
void WriteGeometry(const Rps3Geometry& geometry, ModelWriter& identified);

/// Manufacturing errors of about `scale` metres: each revolute axis turned by up to scale/0.3
/// rad about two axes orthogonal to it (the leg plane tilts and turns); A by up to scale per
/// coordinate (which also shifts the leg plane, d = n.A); s by up to scale/2 per coordinate;
/// L by up to scale/2. Uniform draws from `random`.
Rps3Geometry PerturbGeometry(const Rps3Geometry& geometry, double scale, RandomStream& random);

/// The same machine with {S} replaced by `base_frame` (given in {S}) and {T} by `tool_frame`
/// (given in {T}).
Rps3Geometry ReExpressGeometry(const Rps3Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame);

}  // namespace pkmcal::rps3
