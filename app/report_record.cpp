#include "report_record.h"

#include <map>
#include <string>
#include <vector>

#include "json_numbers.h"
#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/robust_calibration.h"

namespace pkmcal::app {

void AddParametersAndResiduals(const Mechanism& start,
                               const std::shared_ptr<const MeasurementSet>& data,
                               const CalibrationOptions& options, const CalibrationResult& result,
                               nlohmann::json& report) {
  const std::unique_ptr<CalibrationPlan> plan = start.MakeCalibrationPlan(data, options);
  // The start's own store, where the mechanism exposes one (a plugin's may not: Error).
  std::unique_ptr<ParameterStore> nominal_store;
  try {
    nominal_store = start.Parameters();
  } catch (const Error&) {
    nominal_store = nullptr;
  }
  // Every block some sub-problem identified, in the order first met; its standard deviations
  // from the last sub-problem that identified it (a later stage refines an earlier one's).
  std::vector<std::string> order;
  std::map<std::string, std::pair<const StageReport*, const SubProblemReport*>> last;
  std::map<std::string, const std::vector<double>*> std_dev;
  for (const StageReport& stage : result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      for (const auto& [block, values] : part.std_dev_by_block) {
        if (!last.count(block)) order.push_back(block);
        last[block] = {&stage, &part};
        std_dev[block] = &values;
      }
    }
  }
  auto vector_json = [](const Eigen::VectorXd& v) { return FiniteJsonArray(v); };
  nlohmann::json parameters = nlohmann::json::array();
  for (const std::string& name : order) {
    // A block neither the start nor the final estimate holds is a stage's own coordinates of
    // another block (the 3-PRS's planar-linkage r_Q, phi): no nominal value to compare with.
    const ParameterBlock* nominal = plan->initial().Has(name) ? &plan->initial().Get(name)
                                    : nominal_store && nominal_store->Has(name)
                                        ? &nominal_store->Get(name)
                                        : nullptr;
    if (!nominal || !result.parameters || !result.parameters->Has(name)) continue;
    nlohmann::json entry = {{"name", name},
                            {"stage", last[name].first->name},
                            {"limb", last[name].second->limb},
                            {"nominal", vector_json(nominal->value)},
                            {"identified", vector_json(result.parameters->Get(name).value)}};
    const std::vector<double>& sd = *std_dev[name];
    entry["std_dev"] = FiniteJsonArray(
        Eigen::Map<const Eigen::VectorXd>(sd.data(), static_cast<Eigen::Index>(sd.size())));
    parameters.push_back(std::move(entry));
  }
  report["parameters"] = std::move(parameters);

  const int rows = static_cast<int>(data->rows.size());
  nlohmann::json blocks = nlohmann::json::array();
  std::vector<RowResiduals> evaluation;
  if (result.parameters) evaluation = EvaluatePlanRows(*plan, *result.parameters, rows);
  for (const RowResiduals& part : evaluation) {
    blocks.push_back(
        {{"stage", part.stage}, {"limb", part.limb}, {"residuals_per_row", part.block_size}});
  }
  nlohmann::json row_array = nlohmann::json::array();
  for (int k = 0; k < rows; ++k) {
    nlohmann::json norms = nlohmann::json::array();
    for (const RowResiduals& part : evaluation) {
      norms.push_back(k < static_cast<int>(part.norms.size()) ? FiniteJson(part.norms[k])
                                                              : nlohmann::json(nullptr));
    }
    row_array.push_back(
        {{"id", data->rows[k].id}, {"line", data->rows[k].line}, {"norms", std::move(norms)}});
  }
  report["residuals"] = {{"blocks", std::move(blocks)}, {"rows", std::move(row_array)}};
}

}  // namespace pkmcal::app
