#pragma once
// Mechanisms declared by their limbs, for the family "a sphere whose centre moves with the
// input" and a platform that never turns (parallelogram limbs: R = R0, constant).
//
// Limb i keeps its platform joint e_i (in {T}) at the distance L_i from a base-side centre
// c_i(q_i) that moves with the limb's input q_i
//   on a line   (P-S-S, parallelogram-P):  c(q) = C + q a               (a unit; q in metres)
//   on a circle (R-S-S, parallelogram-R):  c(q) = A + Rot(axis, q) c0   (q in radians, c0 ⊥ axis)
// From the declaration (SphereLimbDeclaration) and a geometry (SphereLimbGeometry) the class
// SphereLimbMechanism derives, for any such mechanism:
//   closure  c_i = |R e_i + p - c_i(q_i)| - L_i (i = 1..3) and three equations that fix the
//            orientation to R0: vee((R R0^T - R0 R^T) / 2) (1 m lever: metres per radian),
//            with analytic Jacobians;
//   FK start the platform R0, centred under (side -1) or over (side +1) the centres at input 0,
//            at the height the arms' lengths give, then Newton at input 0 and a first-order
//            guess from there;
//   IK       per limb in closed form (the line's quadratic; the circle's a cos q + b sin q = k,
//            on the declared elbow branch); a pose turned from R0 by more than 1e-6 rad is
//            refused, saying by how much;
//   the identified schema {"platform_rotation": [w,x,y,z], "limbs": [{keys}, x3]} with keys
//   C, a, e, L (line) or A, axis, c, e, L (circle); re-expression in other frames;
//   perturbation; and the staged plan (sphere_limbs_plan.h).
// Independent coordinates x, y, z (the platform's position; its orientation is R0).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/model_node.h"

namespace pkmcal::limbs {

enum class CentrePath { kLine, kCircle };

struct SphereLimb {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< line: C; circle: the pivot A ({S})
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< line: a; circle: axis (unit, {S})
  Eigen::Vector3d crank = Eigen::Vector3d::Zero();       ///< circle: c0, perpendicular to axis
  Eigen::Vector3d e = Eigen::Vector3d::Zero();           ///< platform joint in {T}
  double L = 0.0;                                        ///< arm length (m)
};

/// What a mechanism of the family declares once; the geometry varies per machine.
struct SphereLimbDeclaration {
  std::string name;  ///< registered name, e.g. "linear-delta"
  CentrePath path = CentrePath::kLine;
  /// Where the platform is: +1 on the side of the base normal (the normal of the triangle of
  /// the centres at input 0, limbs 1, 2, 3 counter-clockwise), -1 on the other side.
  double platform_side = -1.0;
  /// Circle: the elbow branch, the sign of axis . ((c(q) - A) x (P - c(q))) with P the
  /// platform joint in {S} (+1 for a Clavel delta's cranks reaching outwards and down).
  double elbow_sign = 1.0;
};

struct SphereLimbGeometry {
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  ///< the platform's constant orientation
  std::vector<SphereLimb> limbs;                     ///< exactly 3
};

/// c(q) and dc/dq of a limb.
Eigen::Vector3d LimbCentre(CentrePath path, const SphereLimb& limb, double q);
Eigen::Vector3d LimbCentreRate(CentrePath path, const SphereLimb& limb, double q);

/// The keys of a limb object in the identified schema: {point, direction, [crank,] e, L}.
std::vector<std::string> LimbKeys(CentrePath path);

/// Reads and checks an `identified` (or explicit `nominal`) block: 3 limbs, unit directions,
/// positive L, for a circle a crank perpendicular to its axis (1e-9 m) and not zero;
/// `platform_rotation` optional (default identity) when `rotation_optional`.
SphereLimbGeometry ReadSphereLimbGeometry(CentrePath path, const ModelNode& node,
                                          bool rotation_optional);
void WriteSphereLimbGeometry(CentrePath path, const SphereLimbGeometry& geometry,
                             ModelWriter& identified);

class SphereLimbMechanism final : public Mechanism {
 public:
  SphereLimbMechanism(SphereLimbDeclaration declaration, SphereLimbGeometry geometry);

  const SphereLimbGeometry& geometry() const { return geometry_; }
  const SphereLimbDeclaration& declaration() const { return declaration_; }
  const Pose& home() const { return home_; }

  std::string name() const override { return declaration_.name; }
  int num_actuators() const override { return 3; }
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  /// Every arm on the declared side of its centre, and for circles the declared elbow.
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override;
  std::vector<std::string> IndependentCoordinates() const override { return {"x", "y", "z"}; }
  Eigen::VectorXd IndependentCoordinatesOf(const Pose& pose) const override;
  std::optional<Pose> CompletePose(const Eigen::VectorXd& independent,
                                   std::string* why) const override;
  InverseKinematicsResult InverseKinematics(const Pose& pose) const override;
  void WriteIdentified(ModelWriter& identified) const override;
  std::unique_ptr<Mechanism> ReExpressed(const Pose& base_frame,
                                         const Pose& tool_frame) const override;
  std::unique_ptr<Mechanism> Perturbed(double scale, RandomStream& random) const override;
  std::unique_ptr<CalibrationPlan> MakeCalibrationPlan(
      std::shared_ptr<const MeasurementSet> data, const CalibrationOptions& options) const override;
  std::unique_ptr<Mechanism> WithParameters(const ParameterStore& parameters) const override;
  /// "platform_rotation" (SO3) and per limb the path's blocks, "limb<k>.e", "limb<k>.L" (the
  /// plan's names). Null directions for the simultaneous methods: e against the path's point
  /// (only C - R0 e is seen) and, for circles, the crank along its axis.
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  double PlatformRadius() const override;
  double BaseRadius() const override;

 private:
  Eigen::Vector3d BaseNormal() const;

  SphereLimbDeclaration declaration_;
  SphereLimbGeometry geometry_;
  Eigen::Vector3d base_normal_;
  Pose home_;
  Eigen::Matrix<double, 6, 3> home_sensitivity_ = Eigen::Matrix<double, 6, 3>::Zero();
};

/// A registry entry for a mechanism declared by its limbs: `create` reads `identified` (or an
/// explicit nominal `limbs`) in the schema, else builds the design with `design_geometry`
/// from the symmetric `nominal` parameters `design_keys`; `write_default_nominal` writes
/// `defaults` under those keys. Topology: three limbs P-U-U (line) or R-U-U (circle), the
/// parallelogram's two pairs of spherical joints counted as universal joints.
MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::vector<double> defaults,
    std::function<SphereLimbGeometry(const std::vector<double>& design)> design_geometry,
    double default_input_range);

}  // namespace pkmcal::limbs
