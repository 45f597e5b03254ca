#include "pkmcal/framework/plan_building.h"

#include <fmt/format.h>

#include <stdexcept>

namespace pkmcal {

std::string ChainBlockName(std::string_view chain, int number, std::string_view role) {
  // Built by hand, not with fmt: plans name their blocks many times per calibration.
  const std::string digits = std::to_string(number);
  std::string name;
  name.reserve(chain.size() + digits.size() + 1 + role.size());
  name.append(chain).append(digits).append(1, '.').append(role);
  return name;
}

std::vector<std::string> ChainBlockNames(std::string_view chain, int chains,
                                         std::initializer_list<std::string_view> roles) {
  std::vector<std::string> names;
  names.reserve(static_cast<size_t>(chains) * roles.size());
  for (int number = 1; number <= chains; ++number) {
    for (std::string_view role : roles) names.push_back(ChainBlockName(chain, number, role));
  }
  return names;
}

PoseSeries MeasuredPoses(const MeasurementSet& data) { return PoseSeries::ViewOf(data.rows); }

std::vector<double> ActuatorInputs(const MeasurementSet& data, int actuator) {
  std::vector<double> inputs;
  inputs.reserve(data.rows.size());
  for (const Measurement& m : data.rows) inputs.push_back(m.inputs[actuator - 1]);
  return inputs;
}

std::vector<ParameterBlock*> BlocksNamed(ParameterStore& store,
                                         const std::vector<std::string>& names) {
  std::vector<ParameterBlock*> blocks;
  blocks.reserve(names.size());
  for (const std::string& name : names) blocks.push_back(&store.Get(name));
  return blocks;
}

namespace {

const Eigen::VectorXd& SizedValue(const ParameterStore& store, const std::string& name,
                                  Eigen::Index size) {
  const Eigen::VectorXd& value = store.Get(name).value;
  if (value.size() != size) {
    throw std::invalid_argument(
        fmt::format("block '{}' has {} values, not {}", name, value.size(), size));
  }
  return value;
}

}  // namespace

double ScalarValue(const ParameterStore& store, const std::string& name) {
  return SizedValue(store, name, 1)[0];
}

Eigen::Vector3d Vector3Value(const ParameterStore& store, const std::string& name) {
  return SizedValue(store, name, 3);
}

}  // namespace pkmcal
