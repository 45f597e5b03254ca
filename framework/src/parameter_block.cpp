#include "pkmcal/framework/parameter_block.h"

#include <fmt/format.h>

#include <algorithm>

#include "pkmcal/framework/error.h"

namespace pkmcal {

ParameterBlock& ParameterStore::Add(ParameterBlock block) {
  // One look-up: where the name would go, reused to insert it.
  const auto at = index_.lower_bound(block.name);
  if (at != index_.end() && at->first == block.name) {
    throw Error(fmt::format("parameter block '{}' exists", block.name));
  }
  if (!block.manifold) block.manifold = std::make_shared<EuclideanManifold>(block.value.size());
  if (block.manifold->AmbientSize() != block.value.size()) {
    throw Error(fmt::format("parameter block '{}': {} values for a {} of ambient size {}",
                            block.name, block.value.size(), block.manifold->Name(),
                            block.manifold->AmbientSize()));
  }
  // Stores grow a block at a time: room for a plan's blocks at once, not a regrowth (and a
  // copy of every name) at each power of two.
  if (names_.size() == names_.capacity()) names_.reserve(std::max<size_t>(32, 2 * names_.size()));
  names_.push_back(block.name);
  auto owned = std::make_unique<ParameterBlock>(std::move(block));
  ParameterBlock& ref = *owned;
  index_.emplace_hint(at, ref.name, std::move(owned));
  return ref;
}

ParameterBlock& ParameterStore::AddEuclidean(const std::string& name,
                                             const Eigen::VectorXd& value) {
  return Add({name, value, std::make_shared<EuclideanManifold>(value.size()), {}, {}});
}

ParameterBlock& ParameterStore::AddScalar(const std::string& name, double value) {
  return AddEuclidean(name, Eigen::VectorXd::Constant(1, value));
}

ParameterBlock& ParameterStore::AddUnitVector(const std::string& name,
                                              const Eigen::Vector3d& value) {
  return Add({name, value.normalized(), std::make_shared<UnitVectorManifold>(), {}, {}});
}

ParameterBlock& ParameterStore::Get(const std::string& name) {
  const auto it = index_.find(name);
  if (it == index_.end()) throw Error(fmt::format("no parameter block '{}'", name));
  return *it->second;
}

const ParameterBlock& ParameterStore::Get(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) throw Error(fmt::format("no parameter block '{}'", name));
  return *it->second;
}

void ParameterStore::Put(const ParameterBlock& block) {
  if (const auto it = index_.find(block.name); it != index_.end()) {
    it->second->value = block.value;
  } else {
    Add(block);
  }
}

std::unique_ptr<ParameterStore> CopyStore(const ParameterStore& store) {
  auto copy = std::make_unique<ParameterStore>();
  for (const std::string& name : store.Names()) copy->Add(store.Get(name));
  return copy;
}

}  // namespace pkmcal
