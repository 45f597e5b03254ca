#pragma once
// The kinematic topology of a parallel mechanism: its bodies, the joints between them, and
// its limbs as chains of joints from the base to the platform. Every mechanism type declares
// one; MechanismRegistry::Register checks it (Topology::Check) before the type is accepted.
//
// The check is structural, not metric: every limb is a chain that leaves the base and reaches
// the platform through bodies of its own, every body is connected, and the mobility by the
// spatial Gruebler-Kutzbach count
//   M = 6 (N - 1 - J) + sum_j f_j      (N bodies including the base, J joints, f_j freedoms)
// equals the declared degrees of freedom. Designs the count does not describe (over-constrained
// ones such as parallelogram limbs, or ones with idle freedoms such as a link between two
// spherical joints spinning about its axis) declare a MobilityException with the count they
// expect and the reason the mechanism has its declared mobility nonetheless.
//
// The graph (bodies as vertices, joints as edges) is built with Boost.Graph in topology.cpp.

#include <optional>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"

namespace pkmcal {

/// A topology that fails its check. The message names the mechanism part at fault (limb,
/// joint or body) and what to change.
class TopologyError : public Error {
 public:
  using Error::Error;
};

/// Lower pairs and the spherical joint. Freedoms: R, P, H 1; C, U 2; E (planar), S 3.
enum class JointType {
  kRevolute,
  kPrismatic,
  kHelical,
  kCylindrical,
  kUniversal,
  kPlanar,
  kSpherical
};

/// The joint's degrees of freedom f.
int JointFreedoms(JointType type);
/// "R", "P", "H", "C", "U", "E", "S".
const char* JointLetter(JointType type);

struct TopologyJoint {
  std::string name;
  JointType type = JointType::kRevolute;
  std::string body_a, body_b;  ///< the two bodies it connects (order free)
};

/// A limb: the names of its joints in order from the base to the platform.
struct TopologyLimb {
  std::string name;
  std::vector<std::string> joints;
};

/// An exception to the Gruebler-Kutzbach count, with its justification.
struct MobilityException {
  int counted_mobility = 0;  ///< what the count gives for this design (checked)
  std::string reason;        ///< why the mechanism has its declared mobility nonetheless
};

class Topology {
 public:
  /// An empty mechanism with `degrees_of_freedom` platform freedoms and the two bodies `base`
  /// and `platform`.
  explicit Topology(int degrees_of_freedom, std::string base = "base",
                    std::string platform = "platform");

  void AddBody(std::string name);
  void AddJoint(std::string name, JointType type, std::string body_a, std::string body_b);
  /// A limb through joints already added, listed from the base to the platform.
  void AddLimb(std::string name, std::vector<std::string> joints);
  /// A serial limb in one call: joints of these types from the base to the platform with one
  /// new body between each two ("<name> body 1", ...), joints "<name> <letter><k>" ("limb 1
  /// P1", "limb 1 R2", "limb 1 S3").
  void AddSerialLimb(const std::string& name, const std::vector<JointType>& joints);
  /// Accepts a mobility count other than the declared degrees of freedom, for this reason.
  void DeclareMobilityException(int counted_mobility, std::string reason);

  int degrees_of_freedom() const { return degrees_of_freedom_; }
  const std::string& base() const { return base_; }
  const std::string& platform() const { return platform_; }
  const std::vector<std::string>& bodies() const { return bodies_; }
  const std::vector<TopologyJoint>& joints() const { return joints_; }
  const std::vector<TopologyLimb>& limbs() const { return limbs_; }
  const std::optional<MobilityException>& mobility_exception() const { return exception_; }

  /// M = 6 (N - 1 - J) + sum of joint freedoms.
  int GrueblerKutzbachMobility() const;
  /// Independent loops of the body graph: J - N + 1 (for a connected graph).
  int IndependentLoops() const;
  /// "8 bodies, 9 joints, 3 limbs (P-R-S x3), mobility 3".
  std::string Summary() const;

  /// Throws TopologyError naming the fault: a duplicated or unknown body, joint or limb, a joint
  /// that connects a body to itself, a limb whose chain does not start at the base, breaks,
  /// revisits a body or ends elsewhere than at the platform, a joint in two limbs, a body
  /// not connected to the base, or a mobility that differs from the declared degrees of
  /// freedom without a matching MobilityException.
  void Check() const;

 private:
  int degrees_of_freedom_;
  std::string base_, platform_;
  std::vector<std::string> bodies_;
  std::vector<TopologyJoint> joints_;
  std::vector<TopologyLimb> limbs_;
  std::optional<MobilityException> exception_;
};

}  // namespace pkmcal
