#pragma once
// An explicit nominal geometry (contract section 2): a model file's "nominal" may give the
// machine's design geometry in the schema of its "identified" block (the joint coordinates off
// a CAD model) instead of the mechanism's symmetric design parameters.

#include <initializer_list>
#include <string_view>

#include "pkmcal/framework/model_node.h"

namespace pkmcal {

/// Whether `nominal` holds the array `key` ("limbs", "legs"): then the mechanism reads it as
/// it reads "identified". Both that array and any of the `symmetric` parameters at once:
/// InvalidValueError naming the first symmetric key found.
bool HasExplicitGeometry(const ModelNode& nominal, std::string_view key,
                         std::initializer_list<std::string_view> symmetric);

}  // namespace pkmcal
