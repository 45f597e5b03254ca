// `pkmcal check-plugin MECHANISM [--model M.json] [--json]`: the conformance kit
// (pkmcal/framework/conformance.h) on one registered mechanism, built-in or loaded.
#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "command_support.h"
#include "commands.h"
#include "json_numbers.h"
#include "pkmcal/framework/conformance.h"
#include "pkmcal/framework/error.h"

namespace pkmcal::app {

int RunCheckPlugin(const MechanismRegistry& registry, const CheckPluginOptions& options) {
  const MechanismType& type = registry.Find(options.mechanism);  // unknown: a usage error
  ConformanceOptions kit;
  std::optional<LoadedModel> model;
  if (!options.model.empty()) {
    model = LoadModel(registry, options.model);
    if (model->file.mechanism() != type.name) {
      throw InputError(fmt::format("{}: a model of the {}, not of the {}", options.model,
                                   model->file.mechanism(), type.name));
    }
    kit.model = &model->file;
  }
  const ConformanceReport report = CheckMechanism(type, kit);
  const std::vector<std::string> failed = report.failed();
  if (options.json) {
    nlohmann::json checks = nlohmann::json::array();
    for (const ConformanceCheck& check : report.checks) {
      checks.push_back({{"name", check.name},
                        {"passed", check.passed || check.skipped},
                        {"skipped", check.skipped},
                        {"worst", FiniteJson(check.worst)},
                        {"tolerance", check.tolerance},
                        {"unit", check.unit},
                        {"detail", check.detail}});
    }
    const nlohmann::json out = {{"mechanism", type.name},    {"source", type.source},
                                {"machine", report.machine}, {"passed", failed.empty()},
                                {"failed", failed},          {"checks", std::move(checks)}};
    fmt::print("{}\n", OutputJson(out, 2));
  } else {
    fmt::print("check-plugin {} ({}), {}:\n", type.name, type.source, report.machine);
    for (const ConformanceCheck& check : report.checks) fmt::print("{}\n", check.Line());
    const auto skipped = std::count_if(report.checks.begin(), report.checks.end(),
                                       [](const ConformanceCheck& c) { return c.skipped; });
    if (failed.empty()) {
      fmt::print("all {} checks pass{}\n", report.checks.size(),
                 skipped > 0 ? fmt::format(" ({} skipped)", skipped) : "");
    }
  }
  if (!failed.empty()) {
    throw Error(fmt::format("check-plugin {}: {} of {} checks fail: {}", type.name, failed.size(),
                            report.checks.size(), fmt::join(failed, ", ")));
  }
  return 0;
}

}  // namespace pkmcal::app
