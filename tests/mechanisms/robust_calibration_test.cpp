// CalibrateRobust (robust_calibration.h) on simulated machines with known planted blunders:
// it must name exactly the planted rows and return the calibration on the other rows; on clean
// data it must leave the plain result (nearly) alone. Truth: the simulation's.
#include "pkmcal/framework/robust_calibration.h"

#include <catch2/catch.hpp>
#include <set>

#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/simulation.h"
#include "pkmcal/mechanisms/prs3/prs3_mechanism.h"
#include "pkmcal/mechanisms/ups6/ups6_mechanism.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

SimulatedExperiment Experiment(const Mechanism& nominal, int levels, double range) {
  ExperimentOptions options;
  options.levels = levels;
  options.range = range;
  options.perturb = 1e-3;
  options.noise_sigma = 5e-6;
  options.seed = 17;
  return SimulateExperiment(nominal, options);
}

// Four rows whose measured platform position is 2 mm off along one axis.
const std::set<int> kPlanted = {4, 27, 60, 101};
MeasurementSet WithBlunders(const MeasurementSet& clean) {
  MeasurementSet data = clean;
  int axis = 0;
  for (const int row : kPlanted)
    data.rows[static_cast<size_t>(row)].pose.position[axis++ % 3] += 2e-3;
  return data;
}

MeasurementSet Without(const MeasurementSet& data, const std::set<int>& rows) {
  MeasurementSet kept = data;
  kept.rows.clear();
  for (size_t k = 0; k < data.rows.size(); ++k) {
    if (!rows.count(static_cast<int>(k))) kept.rows.push_back(data.rows[k]);
  }
  return kept;
}

double HeldOutError(const Mechanism& model, const SimulatedExperiment& experiment) {
  const MeasurementSet truth = NoiseFreePoses(*experiment.truth, experiment.validate);
  return ValidateModel(model, truth).position->rms;
}

void CheckMechanism(const Mechanism& nominal, int levels, double range) {
  const SimulatedExperiment experiment = Experiment(nominal, levels, range);
  REQUIRE(experiment.identify.rows.size() > 102);
  GaussNewtonOptimizer optimizer;
  const auto blunders = std::make_shared<MeasurementSet>(WithBlunders(experiment.identify));
  const RobustCalibration robust = CalibrateRobust(nominal, blunders, optimizer);
  std::set<int> found;
  for (const RowOutlier& o : robust.outliers) {
    found.insert(o.row);
    CHECK(o.id == blunders->rows[static_cast<size_t>(o.row)].id);
    CHECK(o.residual > 1e-4);  // a 2 mm blunder, not noise
  }
  CHECK(found == kPlanted);
  CHECK(robust.fixed_point);
  CHECK(robust.rows_used == static_cast<int>(blunders->rows.size()) - 4);
  // The estimate is the calibration on the clean rows, exactly.
  const Calibration clean =
      Calibrate(nominal, std::make_shared<MeasurementSet>(Without(*blunders, kPlanted)), optimizer);
  const double e_clean = HeldOutError(*clean.identified, experiment);
  const double e_robust = HeldOutError(*robust.calibration.identified, experiment);
  CHECK(e_robust == Approx(e_clean).epsilon(1e-9));
  const Calibration plain = Calibrate(nominal, blunders, optimizer);
  CHECK(HeldOutError(*plain.identified, experiment) > 3.0 * e_clean);  // the blunders matter

  // Clean data: at most 2 rows flagged, accuracy within 5 % of the plain fit.
  const auto data = std::make_shared<MeasurementSet>(experiment.identify);
  const RobustCalibration on_clean = CalibrateRobust(nominal, data, optimizer);
  CHECK(on_clean.outliers.size() <= 2);
  const Calibration plain_clean = Calibrate(nominal, data, optimizer);
  CHECK(HeldOutError(*on_clean.calibration.identified, experiment) <=
        1.05 * HeldOutError(*plain_clean.identified, experiment));
}

}  // namespace

TEST_CASE("CalibrateRobust finds planted blunders: 3-PRS", "[robust]") {
  CheckMechanism(prs3::Prs3Mechanism(prs3::NominalGeometry(testing::NominalDesign())), 6, 0.075);
}

TEST_CASE("CalibrateRobust finds planted blunders: 6-UPS", "[robust]") {
  const ups6::Ups6Mechanism nominal(ups6::NominalGeometry(ups6::Ups6Design{}));
  CheckMechanism(nominal, 3, 0.02);
}
