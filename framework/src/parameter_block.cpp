#include "pkmcal/framework/parameter_block.h"

#include <fmt/format.h>

#include <algorithm>

#include "pkmcal/framework/error.h"

namespace pkmcal {

ParameterBlock* ParameterStore::Find(std::string_view name) const {
  if (blocks_.size() >= kIndexedFrom) {
    const auto it = index_.find(name);
    return it == index_.end() ? nullptr : blocks_[it->second].get();
  }
  for (const std::unique_ptr<ParameterBlock>& block : blocks_) {
    if (block->name == name) return block.get();
  }
  return nullptr;
}

ParameterBlock& ParameterStore::Add(ParameterBlock block) {
  if (Find(block.name)) throw Error(fmt::format("parameter block '{}' exists", block.name));
  if (!block.manifold) block.manifold = std::make_shared<EuclideanManifold>(block.value.size());
  if (block.manifold->AmbientSize() != block.value.size()) {
    throw Error(fmt::format("parameter block '{}': {} values for a {} of ambient size {}",
                            block.name, block.value.size(), block.manifold->Name(),
                            block.manifold->AmbientSize()));
  }
  // Stores grow a block at a time: room for a plan's blocks at once, not a regrowth (and a
  // copy of every name) at each power of two.
  if (names_.size() == names_.capacity()) {
    const size_t room = std::max<size_t>(32, 2 * names_.size());
    names_.reserve(room);
    blocks_.reserve(room);
  }
  names_.push_back(block.name);
  blocks_.push_back(std::make_unique<ParameterBlock>(std::move(block)));
  if (blocks_.size() == kIndexedFrom) {  // large enough to hash: every name so far
    for (size_t k = 0; k < blocks_.size(); ++k) index_.emplace(blocks_[k]->name, k);
  } else if (blocks_.size() > kIndexedFrom) {
    index_.emplace(blocks_.back()->name, blocks_.size() - 1);
  }
  return *blocks_.back();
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
  ParameterBlock* block = Find(name);
  if (!block) throw Error(fmt::format("no parameter block '{}'", name));
  return *block;
}

const ParameterBlock& ParameterStore::Get(const std::string& name) const {
  const ParameterBlock* block = Find(name);
  if (!block) throw Error(fmt::format("no parameter block '{}'", name));
  return *block;
}

void ParameterStore::Put(const ParameterBlock& block) {
  if (ParameterBlock* existing = Find(block.name)) {
    existing->value = block.value;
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
