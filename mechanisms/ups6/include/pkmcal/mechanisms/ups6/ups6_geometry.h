#pragma once
// The 6-UPS (Stewart-Gough platform) geometry: the nominal design (contract section 2) and the
// identified form, per leg k = 1..6 (index 0..5 in code):
//   base joint a in {S}, platform joint b in {T}, leg length L at input 0.
// Closure at inputs q and pose (R, p):  |R b + p - a| = L + q.
// The nominal machine: a_k = r_b [cos beta_k, sin beta_k, 0], b_k = r_p [cos tau_k, sin tau_k, 0]
// with m = floor((k-1)/2) and
//   beta_k = m 120deg -/+ base_half_angle                (odd/even k)
//   tau_k  = m 120deg -/+ (60deg - platform_half_angle)  (odd/even k)
// and L_k = L0_k = |b_k + [0, 0, home_height] - a_k|: every input is 0 at the home pose R = I,
// p = [0, 0, home_height]. One kinematics code path serves nominal and identified machines.

#include <Eigen/Core>
#include <array>

#include "pkmcal/framework/model_node.h"
#include "pkmcal/framework/model_writer.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal::ups6 {

/// The design parameters of model files' "nominal" (metres, radians).
struct Ups6Design {
  double base_radius = 0.50;            ///< |O a_k|
  double base_half_angle = 0.2618;      ///< half the angle between the two joints of a base pair
  double platform_radius = 0.30;        ///< |P b_k|
  double platform_half_angle = 0.2618;  ///< half the angle between a platform pair's joints
  double home_height = 0.60;            ///< platform height above the base at input 0
};

struct Ups6Leg {
  Eigen::Vector3d a;  ///< base joint in {S} (m)
  Eigen::Vector3d b;  ///< platform joint in {T} (m)
  double L = 0.0;     ///< leg length at input 0 (m)
};

struct Ups6Geometry {
  std::array<Ups6Leg, 6> legs;
};

/// beta_k and tau_k of the design for leg index k = 0..5 (radians).
double BaseJointAngle(const Ups6Design& design, int leg_index);
double PlatformJointAngle(const Ups6Design& design, int leg_index);

/// The identified form of the nominal machine.
Ups6Geometry NominalGeometry(const Ups6Design& design);
/// The nominal home pose R = I, p = [0, 0, home_height].
Pose HomePose(const Ups6Design& design);

/// The upward unit normal of the base: of the triangle a_1 a_3 a_5 (counter-clockwise seen from
/// above by the leg numbering), so it does not depend on how {S} is turned.
Eigen::Vector3d BaseNormal(const Ups6Geometry& geometry);
/// The platform's upward unit normal in {T}: of the triangle b_1 b_3 b_5.
Eigen::Vector3d PlatformNormal(const Ups6Geometry& geometry);

/// Reads and checks "nominal": positive radii and home height, half angles in [0, 60deg).
Ups6Design ReadDesign(const ModelNode& nominal);
void WriteDesign(const Ups6Design& design, ModelWriter& nominal);
/// Reads and checks "identified": exactly 6 legs, positive L, base and platform joints that
/// span a plane.
Ups6Geometry ReadGeometry(const ModelNode& identified);
void WriteGeometry(const Ups6Geometry& geometry, ModelWriter& identified);

/// Manufacturing errors of about `scale` metres: a by up to scale per coordinate, b by up to
/// scale/2 per coordinate, L by up to scale/2. Uniform draws from `random`.
Ups6Geometry PerturbGeometry(const Ups6Geometry& geometry, double scale, RandomStream& random);

/// The same machine with {S} replaced by `base_frame` (given in {S}) and {T} by `tool_frame`
/// (given in {T}).
Ups6Geometry ReExpressGeometry(const Ups6Geometry& geometry, const Pose& base_frame,
                               const Pose& tool_frame);

}  // namespace pkmcal::ups6
