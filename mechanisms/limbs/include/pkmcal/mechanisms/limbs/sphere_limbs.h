#pragma once
// Mechanisms declared by their limbs, for the family "a sphere whose centre or radius moves
// with the input": each limb keeps its platform joint e_i (in {T}) on a sphere about a
// base-side centre c_i(q_i) of radius r_i(q_i):
//   on a line   (P-U-S, P-S-S, parallelogram-P): c(q) = C + q a, r = L    (a unit; q in m)
//   on a circle (R-U-S, R-S-S, parallelogram-R): c(q) = A + Rot(axis, q) c0, r = L
//                                                (q in radians, c0 ⊥ axis)
//   growing     (U-P-S, S-P-S):                  c = A, r = L + q          (q in metres)
// Two kinds of platform (SphereLimbDeclaration::motion):
//   kTranslation  three limbs and a platform that never turns (parallelogram limbs: R = R0);
//   kFull         six limbs and a platform free in all six degrees of freedom (6-PUS, 6-RUS,
//                 6-UPS patterns).
// From the declaration (SphereLimbDeclaration) and a geometry (SphereLimbGeometry) the class
// SphereLimbMechanism derives, for any such mechanism:
//   closure  c_i = |R e_i + p - c_i(q_i)| - r_i(q_i), one per limb, and for kTranslation three
//            equations that fix the orientation to R0: vee((R R0^T - R0 R^T) / 2) (1 m lever:
//            metres per radian), with analytic Jacobians;
//   FK start kTranslation: R0, centred under (side -1) or over (side +1) the centres at input
//            0, at the height the arms' lengths give; kFull: the platform level over the
//            base (the normals of limbs 1, 3, 5), turned about the base normal to the best of
//            36 angles and lifted to the side the declaration gives (as the 6-UPS); then
//            Newton at input 0 and a first-order guess from there;
//   IK       per limb in closed form (the line's quadratic; the circle's a cos q + b sin q = k,
//            on the declared elbow branch; the growing sphere's q = |P - A| - L); for
//            kTranslation a pose turned from R0 by more than 1e-6 rad is refused, saying by
//            how much;
//   the identified schema {["platform_rotation": [w,x,y,z],] "<chain>s": [{keys}, xN]} with
//   keys C, a, e, L (line), A, axis, c, e, L (circle) or A, e, L (growing);
//   re-expression in other frames; perturbation; and the staged plan (sphere_limbs_plan.cpp).
// Independent coordinates: x, y, z for kTranslation (the orientation is R0); the default six
// x, y, z, alpha, beta, gamma for kFull.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/model_node.h"

namespace pkmcal::limbs {

enum class CentrePath { kLine, kCircle, kGrowing };
enum class PlatformMotion { kTranslation, kFull };

struct SphereLimb {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< line: C; circle, growing: A ({S})
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< line: a; circle: axis (unit, {S})
  Eigen::Vector3d crank = Eigen::Vector3d::Zero();       ///< circle: c0, perpendicular to axis
  Eigen::Vector3d e = Eigen::Vector3d::Zero();           ///< platform joint in {T}
  double L = 0.0;  ///< arm length (m); growing: the leg's length at input 0
};

/// What a mechanism of the family declares once; the geometry varies per machine.
struct SphereLimbDeclaration {
  std::string name;  ///< registered name, e.g. "linear-delta"
  CentrePath path = CentrePath::kLine;
  PlatformMotion motion = PlatformMotion::kTranslation;  ///< kFull: six limbs
  /// Where the platform is: +1 on the side of the base normal, -1 on the other side. The base
  /// normal: of the triangle of the centres at input 0 of limbs 1, 2, 3 (kTranslation) or
  /// 1, 3, 5 (kFull), counter-clockwise.
  double platform_side = -1.0;
  /// Circle: the elbow branch, the sign of axis . ((c(q) - A) x (P - c(q))) with P the
  /// platform joint in {S} (+1 for a Clavel delta's cranks reaching outwards and down).
  double elbow_sign = 1.0;
  /// What files and block names call a limb: "limb" (the array "limbs", blocks "limb1.L") or
  /// e.g. "leg" ("legs", "leg1.L").
  std::string chain = "limb";
};

struct SphereLimbGeometry {
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  ///< kTranslation: the constant orientation
  std::vector<SphereLimb> limbs;                     ///< 3 (kTranslation) or 6 (kFull)
};

/// 3 for kTranslation, 6 for kFull.
int LimbCount(const SphereLimbDeclaration& declaration);

/// c(q) and dc/dq of a limb (growing: the fixed A and 0).
Eigen::Vector3d LimbCentre(CentrePath path, const SphereLimb& limb, double q);
Eigen::Vector3d LimbCentreRate(CentrePath path, const SphereLimb& limb, double q);

/// The keys of a limb object in the identified schema: {point, [direction,] [crank,] e, L}.
std::vector<std::string> LimbKeys(CentrePath path);

/// Reads and checks an `identified` (or explicit `nominal`) block: LimbCount limbs in the
/// array "<chain>s", unit directions, positive L, for a circle a crank perpendicular to its
/// axis (1e-9 m) and not zero. kTranslation: `platform_rotation` optional (default identity)
/// when `rotation_optional`; kFull: none.
SphereLimbGeometry ReadSphereLimbGeometry(const SphereLimbDeclaration& declaration,
                                          const ModelNode& node, bool rotation_optional);
void WriteSphereLimbGeometry(const SphereLimbDeclaration& declaration,
                             const SphereLimbGeometry& geometry, ModelWriter& identified);

class SphereLimbMechanism final : public Mechanism {
 public:
  SphereLimbMechanism(SphereLimbDeclaration declaration, SphereLimbGeometry geometry);

  const SphereLimbGeometry& geometry() const { return geometry_; }
  const SphereLimbDeclaration& declaration() const { return declaration_; }
  const Pose& home() const { return home_; }

  std::string name() const override { return declaration_.name; }
  int num_actuators() const override { return static_cast<int>(geometry_.limbs.size()); }
  void EvaluateClosure(const Eigen::VectorXd& inputs, const Pose& pose, Vector6d* c,
                       const ClosureJacobians& jacobians = {}) const override;
  Pose InitialGuess(const Eigen::VectorXd& inputs) const override;
  /// Every arm on the declared side of its centre, for circles the declared elbow; for kFull
  /// also the platform facing the base's side (its normal of e_1, e_3, e_5 along the base's).
  bool InWorkingAssemblyMode(const Eigen::VectorXd& inputs, const Pose& pose) const override;
  std::vector<std::string> IndependentCoordinates() const override;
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
  /// kTranslation: "platform_rotation" (SO3); then per limb the path's blocks, "<chain>K.e",
  /// "<chain>K.L" (the plan's names). Null directions for the simultaneous methods under
  /// kTranslation: e against the path's point (only C - R0 e is seen); for circles the crank
  /// along its axis.
  std::unique_ptr<ParameterStore> Parameters() const override;
  Eigen::MatrixXd ClosureParameterJacobian(const Eigen::VectorXd& inputs,
                                           const Pose& pose) const override;
  double PlatformRadius() const override;
  double BaseRadius() const override;

 private:
  bool Translational() const { return declaration_.motion == PlatformMotion::kTranslation; }
  Eigen::Vector3d BaseNormal() const;
  Eigen::Vector3d PlatformNormal() const;
  void FindFullHome();
  /// Limb k's input that puts its platform joint at P ({S}), or false with `failure` set.
  bool LimbInput(int k, const Eigen::Vector3d& P, double* q, std::string* failure) const;

  SphereLimbDeclaration declaration_;
  SphereLimbGeometry geometry_;
  Eigen::Vector3d base_normal_;
  Eigen::Vector3d platform_normal_ = Eigen::Vector3d::UnitZ();  ///< kFull only
  Pose home_;
  // FK's first-order sensitivity at home: 6 x 3 (kTranslation) or 6 x 6 (kFull), kept apart
  // so the translational mechanisms' arithmetic stays that of fixed-size products.
  Eigen::Matrix<double, 6, 3> home_sensitivity_ = Eigen::Matrix<double, 6, 3>::Zero();
  Matrix6d home_sensitivity6_ = Matrix6d::Zero();
};

/// A registry entry for a mechanism declared by its limbs: `create` reads `identified` (or an
/// explicit nominal "<chain>s") in the schema, else builds the design with `read_design` from
/// the model file's `nominal` (whose keys `design_keys` may not be given beside an explicit
/// geometry); `write_default_nominal` writes the default design. Topology: kTranslation,
/// three limbs P-U-U (line), R-U-U (circle) or U-P-U (growing), the parallelogram's two pairs
/// of spherical joints counted as universal joints; kFull, six limbs P-U-S, R-U-S or U-P-S.
MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::function<SphereLimbGeometry(const ModelNode& nominal)> read_design,
    std::function<void(ModelWriter& nominal)> write_default_nominal, double default_input_range);

/// The same for a design of positive numbers: `design_geometry` receives the values of
/// `design_keys` (each read with ModelNode::PositiveNumber), `defaults` are written by init.
MechanismType SphereLimbMechanismType(
    const SphereLimbDeclaration& declaration, std::vector<std::string> design_keys,
    std::vector<double> defaults,
    std::function<SphereLimbGeometry(const std::vector<double>& design)> design_geometry,
    double default_input_range);

}  // namespace pkmcal::limbs
