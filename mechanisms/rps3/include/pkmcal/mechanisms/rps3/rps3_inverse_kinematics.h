#pragma once
// Inverse kinematics of the 3-RPS: the parasitic motion (gamma, x, y) from the independent pose
// variables (alpha, beta, z), then the leg inputs.

#include <optional>
#include <string>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/mechanisms/rps3/rps3_geometry.h"

namespace pkmcal::rps3 {

/// The nominal machine's parasitic rotation gamma(alpha, beta) = atan2(-sin a sin b, cos a +
/// cos b): the same as the 3-PRS's (seed Eq. 5), since both keep joints s_i = r u_i in the
/// vertical planes through O at th_i. The root hint for identified machines.
double NominalGamma(double alpha, double beta);

/// The pose with the given alpha, beta, z whose spherical joints lie in their legs' planes
/// n_i.(R s_i + p) = n_i.A_i (PoseOnThreePlanes with offsets d_i = n_i.A_i), gamma the root
/// nearest NominalGamma.
std::optional<Pose> ParasiticMotion(const Rps3Geometry& geometry, double alpha, double beta,
                                    double z, std::string* why);

/// The leg inputs for a pose, in closed form: q_i = |R s_i + p - A_i| - L_i. Fails, naming the
/// limb, for a pose where a leg does not reach upward from its base joint (along BaseNormal).
InverseKinematicsResult LegInputs(const Rps3Geometry& geometry, const Pose& pose);

}  // namespace pkmcal::rps3
