#pragma once
// Optimizers by name. A family registers a prefix ("nlopt:") and makes an optimizer for any
// name after it, or refuses it listing the valid ones.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/optimizer.h"

namespace pkmcal {

class OptimizerRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Optimizer>()>;
  /// Makes an optimizer for the name after the prefix; throws UsageError if it is not valid.
  using FamilyFactory = std::function<std::unique_ptr<Optimizer>(const std::string& suffix)>;

  void Register(const std::string& name, Factory factory);
  /// `examples` are listed as valid names (e.g. "nlopt:LD_SLSQP").
  void RegisterFamily(const std::string& prefix, FamilyFactory factory,
                      std::vector<std::string> examples);
  /// Throws UsageError listing the valid names if `name` is unknown.
  std::unique_ptr<Optimizer> Create(const std::string& name) const;
  /// Every plain name and every listed family member.
  std::vector<std::string> Names() const;

 private:
  std::map<std::string, Factory> factories_;
  std::vector<std::string> order_;
  struct Family {
    std::string prefix;
    FamilyFactory factory;
    std::vector<std::string> examples;
  };
  std::vector<Family> families_;
};

/// Registers gauss-newton and levenberg-marquardt.
void RegisterNativeOptimizers(OptimizerRegistry& registry);

}  // namespace pkmcal
