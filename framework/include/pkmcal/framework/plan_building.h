#pragma once
// Helpers for writing a mechanism's calibration plan (Mechanism::MakeCalibrationPlan): the
// names of a limb's parameter blocks, the data columns a limb's constraints take, and block
// lookups by name. The built-in mechanisms use them exactly as an outside plugin would.

#include <Eigen/Core>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/parameter_block.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/pose_series.h"

namespace pkmcal {

/// The name of a chain's parameter block: ChainBlockName("limb", 2, "n") is "limb2.n".
/// Chains are numbered from 1, as in the model files and reports.
std::string ChainBlockName(std::string_view chain, int number, std::string_view role);

/// Every chain's blocks of these roles, chain by chain: ChainBlockNames("limb", 2, {"n", "d"})
/// is {"limb1.n", "limb1.d", "limb2.n", "limb2.d"} (a stage's consumed or produced blocks).
std::vector<std::string> ChainBlockNames(std::string_view chain, int chains,
                                         std::initializer_list<std::string_view> roles);

/// The measured pose of every row, in row order: the data a pose-based constraint takes. A
/// view of `data`'s rows, not a copy (every limb's constraints share them): `data` must
/// outlive the constraints made from it, as the MeasurementSet a plan's stages hold does.
PoseSeries MeasuredPoses(const MeasurementSet& data);

/// Input `actuator` (numbered from 1) of every row, in row order (m or rad).
std::vector<double> ActuatorInputs(const MeasurementSet& data, int actuator);

/// The blocks of `store` with these names, in this order (for AddTermOnBlocks). Throws, as
/// ParameterStore::Get does, for a name the store does not hold.
std::vector<ParameterBlock*> BlocksNamed(ParameterStore& store,
                                         const std::vector<std::string>& names);

/// The value of a one-element block; std::invalid_argument if it has another size.
double ScalarValue(const ParameterStore& store, const std::string& name);

/// The value of a three-element block (a point, or a unit vector's ambient coordinates);
/// std::invalid_argument if it has another size.
Eigen::Vector3d Vector3Value(const ParameterStore& store, const std::string& name);

}  // namespace pkmcal
