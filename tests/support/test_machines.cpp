#include "support/test_machines.h"

#include "pkmcal/framework/random_stream.h"
#include "pkmcal/framework/simulation.h"

namespace pkmcal::testing {

prs3::Prs3Design NominalDesign() { return prs3::Prs3Design{0.314, 0.2, 0.514, 0.30}; }

prs3::Prs3Geometry PerturbedGeometry(unsigned seed, double scale) {
  RandomStream random(seed);
  return prs3::PerturbGeometry(prs3::NominalGeometry(NominalDesign()), scale, random);
}

std::vector<Eigen::VectorXd> SeedGrid() { return InputGrid(3, 6, 0.075); }

}  // namespace pkmcal::testing

#include <catch2/catch.hpp>

namespace {
// Print doubles in failure messages with every digit (Catch2's default is 10 significant).
const bool kFullPrecision = [] {
  Catch::StringMaker<double>::precision = 17;
  return true;
}();
}  // namespace
