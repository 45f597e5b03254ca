#pragma once
// Numbers as the command line's JSON outputs write them: a non-finite value is null (JSON has
// no NaN or infinity), so a reader never meets a value it cannot parse.

#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>

namespace pkmcal::app {

inline nlohmann::json FiniteJson(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

inline nlohmann::json FiniteJsonArray(const Eigen::VectorXd& v) {
  nlohmann::json array = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(FiniteJson(v[i]));
  return array;
}

}  // namespace pkmcal::app
