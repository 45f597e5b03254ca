#pragma once
// Helpers shared by the command implementations.

#include <Eigen/Core>
#include <memory>
#include <string>

#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/mechanism_registry.h"
#include "pkmcal/framework/model_file.h"
#include "pkmcal/framework/pose.h"

namespace pkmcal::app {

/// "a,b,c" -> numbers; throws UsageError naming `option` and the element at fault.
Eigen::VectorXd ParseNumberList(const std::string& text, const std::string& option,
                                int expected_count);

struct LoadedModel {
  ModelFile file;
  std::unique_ptr<Mechanism> mechanism;
};
LoadedModel LoadModel(const MechanismRegistry& registry, const std::string& path);

}  // namespace pkmcal::app
