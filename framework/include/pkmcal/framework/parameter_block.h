#pragma once
// Named parameter blocks: the unknowns of identification problems.

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "pkmcal/framework/manifold.h"

namespace pkmcal {

/// One named block of parameters ("limb1.n") on its manifold, in ambient coordinates. SI units:
/// metres for lengths and positions, radians for angles.
struct ParameterBlock {
  std::string name;
  Eigen::VectorXd value;
  std::shared_ptr<const Manifold> manifold;
  /// Optional box bounds on the ambient values (Euclidean blocks only).
  std::optional<Eigen::VectorXd> lower, upper;
};

/// Blocks by name. Names are unique; order of insertion is kept for reports.
class ParameterStore {
 public:
  /// Adds a block; throws Error if the name is taken or the value does not fit the manifold.
  ParameterBlock& Add(ParameterBlock block);
  /// Shorthands for the common manifolds.
  ParameterBlock& AddEuclidean(const std::string& name, const Eigen::VectorXd& value);
  ParameterBlock& AddScalar(const std::string& name, double value);
  ParameterBlock& AddUnitVector(const std::string& name, const Eigen::Vector3d& value);

  bool Has(const std::string& name) const { return Find(name) != nullptr; }
  /// The block of that name; throws Error naming it if there is none.
  ParameterBlock& Get(const std::string& name);
  const ParameterBlock& Get(const std::string& name) const;
  /// Sets an existing block's value, or adds a copy of `block` if absent.
  void Put(const ParameterBlock& block);
  const std::vector<std::string>& Names() const { return names_; }

 private:
  // The block of that name, or null. A plan's stores hold a few dozen blocks at most: they are
  // searched in order (no tree of strings to build for every sub-problem's store, nor a node
  // allocated per block); a store of more than kIndexedFrom blocks is also hashed by name.
  ParameterBlock* Find(std::string_view name) const;
  static constexpr size_t kIndexedFrom = 32;

  std::vector<std::string> names_;
  std::vector<std::unique_ptr<ParameterBlock>> blocks_;  // as names_, in insertion order
  std::unordered_map<std::string_view, size_t> index_;   // their names (views of the blocks')
};

/// A deep copy of a store.
std::unique_ptr<ParameterStore> CopyStore(const ParameterStore& store);

}  // namespace pkmcal
