#pragma once
// The 3-PRS geometry: the nominal design (the seed's Section 2, contract section 2) and the
// identified form of the seed's Section 3, per limb i = 1..3 (index 0..2 in code):
//   limb plane {x : n.x = d} in {S} (n unit)          -- step 1, Eqs. (8)-(11)
//   spherical joint s in {T}                           -- step 1
//   slider revolute-joint point Q at input 0, in {S}   -- step 2, Eqs. (12)-(16)
//   unit slider direction qhat in {S}, link length l   -- step 2
// Closure at inputs q and pose (R, p):  n.(R s + p) = d  and  |R s + p - Q - q qhat| = l.
// The nominal machine is the special case n = v_i, d = 0, s = r_s u_i, Q = r_p u_i + h z,
// qhat = z, l = link_length, so one kinematics code path serves nominal and identified.

#include <Eigen/Core>
#include <array>

#include "pkmcal/framework/model_node.h"
#include "pkmcal/framework/model_writer.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal::prs3 {

/// The design parameters of model files' "nominal" (metres).
struct Prs3Design {
  double base_radius = 0.314;    ///< r_p: |O P_i|, the prismatic axes' distance from O
  double platform_radius = 0.2;  ///< r_s: |P S_i| on the platform
  double link_length = 0.514;    ///< l
  double home_height = 0.30;     ///< slider height above the base plane at input 0
};

struct Prs3Limb {
  Eigen::Vector3d n;     ///< unit normal of the limb plane, in {S}
  double d = 0.0;        ///< the plane's signed distance from O along n (m)
  Eigen::Vector3d s;     ///< spherical joint in {T} (m)
  Eigen::Vector3d Q;     ///< slider revolute-joint point at input 0, in {S} (m)
  Eigen::Vector3d qhat;  ///< unit slider direction in {S}
  double l = 0.0;        ///< link length (m)
};

struct Prs3Geometry {
  std::array<Prs3Limb, 3> limbs;
};

/// u_i = [cos th_i, sin th_i, 0], th_i = 2 i pi / 3 for limb index i = 0..2 (Eq. 1).
Eigen::Vector3d RadialAxis(int limb_index);
/// v_i = [-sin th_i, cos th_i, 0]: the nominal revolute axis and limb-plane normal.
Eigen::Vector3d RevoluteAxis(int limb_index);

/// The identified form of the nominal machine.
Prs3Geometry NominalGeometry(const Prs3Design& design);

/// Reads and checks "nominal" (positive radii and length, a reachable link).
Prs3Design ReadDesign(const ModelNode& nominal);
void WriteDesign(const Prs3Design& design, ModelWriter& nominal);
/// Reads and checks "identified": 3 limbs, unit n and qhat (normalised when within 1e-6),
/// positive l.
Prs3Geometry ReadGeometry(const ModelNode& identified);
void WriteGeometry(const Prs3Geometry& geometry, ModelWriter& identified);

/// Manufacturing errors of about `scale` metres: each plane turned by up to scale/0.3 rad
/// about two in-plane axes and shifted by up to scale; s by up to scale/2 per coordinate;
/// Q by up to scale, kept in its plane; qhat kept in the plane, turned in it by up to
/// scale/0.3 rad; l by up to scale/2. Uniform draws from `random`.
Prs3Geometry PerturbGeometry(const Prs3Geometry& geometry, double scale, RandomStream& random);

/// The same machine with {S} replaced by `base_frame` (given in {S}) and {T} by `tool_frame`
/// (given in {T}).
Prs3Geometry ReExpressGeometry(const Prs3Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame);

}  // namespace pkmcal::prs3
