#pragma once
// Machines and data sets for tests, built from the public API with fixed seeds.

#include <memory>
#include <vector>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/mechanisms/prs3/prs3_geometry.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"

namespace pkmcal::testing {

/// The contract's nominal 3-PRS design.
prs3::Prs3Design NominalDesign();

/// A 3-PRS with manufacturing errors of ~1 mm (seeded), in its joint frames.
prs3::Prs3Geometry PerturbedGeometry(unsigned seed = 7, double scale = 1e-3);

/// The seed's Eq. (24) grid: 6 levels per slider over +-75 mm, 216 configurations.
std::vector<Eigen::VectorXd> SeedGrid();

}  // namespace pkmcal::testing
