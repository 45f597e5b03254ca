#include "pkmcal/framework/optimizer_registry.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "pkmcal/framework/error.h"

namespace pkmcal {

void OptimizerRegistry::Register(const std::string& name, Factory factory) {
  if (factories_.count(name))
    throw UsageError(fmt::format("optimizer '{}' is already registered", name));
  factories_[name] = std::move(factory);
  order_.push_back(name);
}

void OptimizerRegistry::RegisterFamily(const std::string& prefix, FamilyFactory factory,
                                       std::vector<std::string> examples) {
  families_.push_back({prefix, std::move(factory), std::move(examples)});
}

std::unique_ptr<Optimizer> OptimizerRegistry::Create(const std::string& name) const {
  const auto it = factories_.find(name);
  if (it != factories_.end()) return it->second();
  for (const Family& family : families_) {
    if (name.rfind(family.prefix, 0) != 0) continue;
    try {
      return family.factory(name.substr(family.prefix.size()));
    } catch (const UsageError& e) {
      // The family lists its own valid names; add the others.
      throw UsageError(fmt::format("{}; other optimizers: {}", e.what(), fmt::join(order_, ", ")));
    }
  }
  throw UsageError(
      fmt::format("unknown optimizer '{}' (valid: {})", name, fmt::join(Names(), ", ")));
}

std::vector<std::string> OptimizerRegistry::Names() const {
  std::vector<std::string> names = order_;
  for (const Family& family : families_) {
    names.insert(names.end(), family.examples.begin(), family.examples.end());
  }
  return names;
}

void RegisterNativeOptimizers(OptimizerRegistry& registry) {
  registry.Register("gauss-newton", [] { return std::make_unique<GaussNewtonOptimizer>(); });
  registry.Register("levenberg-marquardt",
                    [] { return std::make_unique<LevenbergMarquardtOptimizer>(); });
}

}  // namespace pkmcal
