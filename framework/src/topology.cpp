#include "pkmcal/framework/topology.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/connected_components.hpp>
#include <map>
#include <set>

namespace pkmcal {
namespace {

// Bodies are vertices, joints are edges carrying their index into Topology::joints().
struct JointEdge {
  int joint = -1;
};
using BodyGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS,
                                        boost::no_property, JointEdge>;

std::string Sequence(const Topology& topology, const TopologyLimb& limb) {
  std::vector<std::string> letters;
  for (const std::string& name : limb.joints) {
    for (const TopologyJoint& joint : topology.joints()) {
      if (joint.name == name) letters.push_back(JointLetter(joint.type));
    }
  }
  return fmt::format("{}", fmt::join(letters, "-"));
}

int LimbFreedoms(const Topology& topology, const TopologyLimb& limb) {
  int freedoms = 0;
  for (const std::string& name : limb.joints) {
    for (const TopologyJoint& joint : topology.joints()) {
      if (joint.name == name) freedoms += JointFreedoms(joint.type);
    }
  }
  return freedoms;
}

}  // namespace

int JointFreedoms(JointType type) {
  switch (type) {
    case JointType::kRevolute:
    case JointType::kPrismatic:
    case JointType::kHelical:
      return 1;
    case JointType::kCylindrical:
    case JointType::kUniversal:
      return 2;
    case JointType::kPlanar:
    case JointType::kSpherical:
      return 3;
  }
  return 0;
}

const char* JointLetter(JointType type) {
  switch (type) {
    case JointType::kRevolute:
      return "R";
    case JointType::kPrismatic:
      return "P";
    case JointType::kHelical:
      return "H";
    case JointType::kCylindrical:
      return "C";
    case JointType::kUniversal:
      return "U";
    case JointType::kPlanar:
      return "E";
    case JointType::kSpherical:
      return "S";
  }
  return "?";
}

Topology::Topology(int degrees_of_freedom, std::string base, std::string platform)
    : degrees_of_freedom_(degrees_of_freedom),
      base_(std::move(base)),
      platform_(std::move(platform)),
      bodies_{base_, platform_} {}

void Topology::AddBody(std::string name) { bodies_.push_back(std::move(name)); }

void Topology::AddJoint(std::string name, JointType type, std::string body_a, std::string body_b) {
  joints_.push_back({std::move(name), type, std::move(body_a), std::move(body_b)});
}

void Topology::AddLimb(std::string name, std::vector<std::string> joints) {
  limbs_.push_back({std::move(name), std::move(joints)});
}

void Topology::AddSerialLimb(const std::string& name, const std::vector<JointType>& joints) {
  std::vector<std::string> names;
  std::string previous = base_;
  for (size_t k = 0; k < joints.size(); ++k) {
    const bool last = k + 1 == joints.size();
    const std::string next = last ? platform_ : fmt::format("{} body {}", name, k + 1);
    if (!last) AddBody(next);
    names.push_back(fmt::format("{} {}{}", name, JointLetter(joints[k]), k + 1));
    AddJoint(names.back(), joints[k], previous, next);
    previous = next;
  }
  AddLimb(name, std::move(names));
}

void Topology::DeclareMobilityException(int counted_mobility, std::string reason) {
  exception_ = MobilityException{counted_mobility, std::move(reason)};
}

int Topology::GrueblerKutzbachMobility() const {
  int freedoms = 0;
  for (const TopologyJoint& joint : joints_) freedoms += JointFreedoms(joint.type);
  const int bodies = static_cast<int>(bodies_.size());
  const int joints = static_cast<int>(joints_.size());
  return 6 * (bodies - 1 - joints) + freedoms;
}

int Topology::IndependentLoops() const {
  return static_cast<int>(joints_.size()) - static_cast<int>(bodies_.size()) + 1;
}

std::string Topology::Summary() const {
  std::vector<std::string> sequences;
  for (const TopologyLimb& limb : limbs_) sequences.push_back(Sequence(*this, limb));
  std::string limbs = fmt::format("{}", fmt::join(sequences, ", "));
  if (!sequences.empty() && std::set<std::string>(sequences.begin(), sequences.end()).size() == 1) {
    limbs = fmt::format("{} x{}", sequences.front(), sequences.size());
  }
  return fmt::format("{} bodies, {} joints, {} limbs ({}), mobility {}", bodies_.size(),
                     joints_.size(), limbs_.size(), limbs, GrueblerKutzbachMobility());
}

void Topology::Check() const {
  if (degrees_of_freedom_ < 1 || degrees_of_freedom_ > 6) {
    throw TopologyError(
        fmt::format("topology: a rigid platform has 1 to 6 degrees of freedom, {} are declared",
                    degrees_of_freedom_));
  }
  if (base_ == platform_) {
    throw TopologyError(
        fmt::format("topology: the base and the platform are the same body '{}'", base_));
  }
  std::map<std::string, int> body_index;
  for (const std::string& body : bodies_) {
    if (body.empty()) throw TopologyError("topology: a body has no name");
    if (!body_index.emplace(body, static_cast<int>(body_index.size())).second) {
      throw TopologyError(fmt::format("topology: two bodies are named '{}'", body));
    }
  }
  BodyGraph graph(bodies_.size());
  std::map<std::string, int> joint_index;
  for (size_t j = 0; j < joints_.size(); ++j) {
    const TopologyJoint& joint = joints_[j];
    if (joint.name.empty()) throw TopologyError("topology: a joint has no name");
    if (!joint_index.emplace(joint.name, static_cast<int>(j)).second) {
      throw TopologyError(fmt::format("topology: two joints are named '{}'", joint.name));
    }
    for (const std::string& body : {joint.body_a, joint.body_b}) {
      if (!body_index.count(body)) {
        throw TopologyError(
            fmt::format("topology: joint '{}' connects body '{}', which is not "
                        "declared (AddBody)",
                        joint.name, body));
      }
    }
    if (joint.body_a == joint.body_b) {
      throw TopologyError(fmt::format("topology: joint '{}' connects body '{}' to itself",
                                      joint.name, joint.body_a));
    }
    boost::add_edge(body_index.at(joint.body_a), body_index.at(joint.body_b),
                    JointEdge{static_cast<int>(j)}, graph);
  }

  if (limbs_.empty()) throw TopologyError("topology: the mechanism declares no limb");
  const int base = body_index.at(base_);
  const int platform = body_index.at(platform_);
  std::map<int, std::string> joint_owner;
  std::set<std::string> limb_names;
  for (const TopologyLimb& limb : limbs_) {
    const std::string what = fmt::format("topology: limb '{}'", limb.name);
    if (!limb_names.insert(limb.name).second) {
      throw TopologyError(fmt::format("topology: two limbs are named '{}'", limb.name));
    }
    if (limb.joints.empty()) throw TopologyError(what + " has no joints");
    // Walk the chain along the graph's edges from the base.
    int body = base;
    std::set<int> visited = {base};
    for (size_t k = 0; k < limb.joints.size(); ++k) {
      const std::string& name = limb.joints[k];
      const auto found = joint_index.find(name);
      if (found == joint_index.end()) {
        throw TopologyError(fmt::format("{}: joint '{}' is not declared (AddJoint)", what, name));
      }
      const auto [owner, fresh] = joint_owner.emplace(found->second, limb.name);
      if (!fresh) {
        throw TopologyError(
            fmt::format("{}: joint '{}' is also in limb '{}': limbs share no "
                        "joints",
                        what, name, owner->second));
      }
      int next = -1;
      for (const auto& edge : boost::make_iterator_range(boost::out_edges(body, graph))) {
        if (graph[edge].joint == found->second) next = static_cast<int>(boost::target(edge, graph));
      }
      if (next < 0) {
        throw TopologyError(fmt::format(
            "{}: joint {} '{}' does not touch body '{}', where the chain from the base '{}' "
            "has arrived: list the limb's joints in order from the base to the platform",
            what, k + 1, name, bodies_[body], base_));
      }
      if (!visited.insert(next).second) {
        throw TopologyError(fmt::format("{}: the chain returns to body '{}' at joint '{}'", what,
                                        bodies_[next], name));
      }
      if (next == platform && k + 1 < limb.joints.size()) {
        throw TopologyError(
            fmt::format("{}: the chain reaches the platform at joint '{}', "
                        "before its last joint '{}'",
                        what, name, limb.joints.back()));
      }
      body = next;
    }
    if (body != platform) {
      throw TopologyError(fmt::format(
          "{} ends at body '{}' and does not reach the platform '{}': every limb connects the "
          "base and the platform",
          what, bodies_[body], platform_));
    }
  }

  std::vector<int> component(bodies_.size());
  boost::connected_components(
      graph,
      boost::make_iterator_property_map(component.begin(), boost::get(boost::vertex_index, graph)));
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (component[b] != component[base]) {
      throw TopologyError(
          fmt::format("topology: body '{}' is not connected to the base '{}'", bodies_[b], base_));
    }
  }

  const int mobility = GrueblerKutzbachMobility();
  if (exception_) {
    if (exception_->reason.empty()) {
      throw TopologyError("topology: a mobility exception needs a reason");
    }
    if (exception_->counted_mobility != mobility) {
      throw TopologyError(fmt::format(
          "topology: the mobility exception is declared for a Gruebler-Kutzbach count of {}, "
          "but the count is {} ({})",
          exception_->counted_mobility, mobility, Summary()));
    }
    return;
  }
  if (mobility != degrees_of_freedom_) {
    std::vector<std::string> limbs;
    for (const TopologyLimb& limb : limbs_) {
      limbs.push_back(fmt::format("limb '{}' {} ({} freedoms)", limb.name, Sequence(*this, limb),
                                  LimbFreedoms(*this, limb)));
    }
    throw TopologyError(fmt::format(
        "topology: the Gruebler-Kutzbach count M = 6 (N - 1 - J) + sum f = 6 ({} - 1 - {}) + {} "
        "= {} differs from the {} declared degrees of freedom; {}: check the joint types, or "
        "declare a mobility exception with its reason if the design is over-constrained or has "
        "idle freedoms (such as a link spinning between two spherical joints)",
        bodies_.size(), joints_.size(),
        mobility - 6 * (static_cast<int>(bodies_.size()) - 1 - static_cast<int>(joints_.size())),
        mobility, degrees_of_freedom_, fmt::join(limbs, ", ")));
  }
}

}  // namespace pkmcal
