// K-fold cross-validation (cross_validation.h) and inputs files (inputs_csv.h).

#include "pkmcal/framework/cross_validation.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/inputs_csv.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/simulation.h"
#include "support/test_machines.h"

using namespace pkmcal;

namespace {

prs3::Prs3Mechanism Nominal() {
  return prs3::Prs3Mechanism(prs3::NominalGeometry(testing::NominalDesign()));
}

MeasurementSet Rows(int n) {
  MeasurementSet set;
  set.source = "rows.csv";
  for (int i = 0; i < n; ++i) {
    Measurement m;
    m.id = "r" + std::to_string(i);
    m.line = i + 2;
    m.inputs = Eigen::VectorXd::Constant(3, i);
    set.rows.push_back(m);
  }
  return set;
}

}  // namespace

TEST_CASE("Cross-validation folds: data row i in fold i mod K, each row held out once",
          "[cross-validation]") {
  const MeasurementSet data = Rows(10);
  std::multiset<std::string> held;
  for (int fold = 0; fold < 3; ++fold) {
    const MeasurementSet out = FoldRows(data, fold, 3, true);
    const MeasurementSet in = FoldRows(data, fold, 3, false);
    CHECK(out.rows.size() + in.rows.size() == 10);
    // Hand-listed: fold 0 holds rows 0, 3, 6, 9; fold 1 rows 1, 4, 7; fold 2 rows 2, 5, 8.
    const std::vector<std::vector<int>> expected = {{0, 3, 6, 9}, {1, 4, 7}, {2, 5, 8}};
    REQUIRE(out.rows.size() == expected[fold].size());
    for (size_t k = 0; k < out.rows.size(); ++k) {
      CHECK(out.rows[k].id == "r" + std::to_string(expected[fold][k]));
      CHECK(out.rows[k].line == expected[fold][k] + 2);
    }
    for (const Measurement& m : in.rows) CHECK(CrossValidationFold(m.line - 2, 3) != fold);
    for (const Measurement& m : out.rows) held.insert(m.id);
  }
  CHECK(held.size() == 10);
  CHECK(std::set<std::string>(held.begin(), held.end()).size() == 10);
}

TEST_CASE("Cross-validation: K from 2 to the row count, else a usage error", "[cross-validation]") {
  const MeasurementSet data = Rows(4);
  int calls = 0;
  const CalibrateFunction never = [&](std::shared_ptr<const MeasurementSet>) -> Calibration {
    ++calls;
    throw Error("not called");
  };
  CHECK_THROWS_AS(CrossValidate(data, 1, never), UsageError);
  CHECK_THROWS_AS(CrossValidate(data, 5, never), UsageError);
  CHECK(calls == 0);
  // A fold's failure names the fold (1-based) and keeps its class.
  CHECK_THROWS_WITH(CrossValidate(data, 2, never),
                    Catch::Contains("cross-validation fold 1 of 2 (2 training rows): not called"));
}

TEST_CASE(
    "Cross-validation of the 3-PRS: each row's error is that of the model trained "
    "without its fold",
    "[cross-validation]") {
  ExperimentOptions options;
  options.perturb = 1e-3;
  options.noise_sigma = 5e-6;
  options.levels = 4;
  options.seed = 3;
  const prs3::Prs3Mechanism nominal = Nominal();
  const SimulatedExperiment experiment = SimulateExperiment(nominal, options);
  const MeasurementSet& data = experiment.all.data;
  GaussNewtonOptimizer gauss_newton;
  CalibrationOptions calibration_options;
  calibration_options.refine = true;
  const CalibrateFunction calibrate = [&](std::shared_ptr<const MeasurementSet> rows) {
    return Calibrate(nominal, std::move(rows), gauss_newton, calibration_options);
  };
  const int K = 4;
  const CrossValidation cv = CrossValidate(data, K, calibrate);
  REQUIRE(cv.folds == K);
  REQUIRE(cv.held_out.rows.size() == data.rows.size());
  CHECK(cv.held_out.fk_failures == 0);
  // Recomputed from the definition: calibrate on the other folds, validate on the fold.
  std::vector<double> position;
  for (int fold = 0; fold < K; ++fold) {
    const Calibration c =
        calibrate(std::make_shared<MeasurementSet>(FoldRows(data, fold, K, false)));
    for (size_t i = static_cast<size_t>(fold); i < data.rows.size(); i += K) {
      const ValidationReport one =
          ValidateModel(*c.identified, {data.source, data.form, {data.rows[i]}});
      CHECK(cv.held_out.rows[i].id == data.rows[i].id);
      CHECK(cv.held_out.rows[i].error.position_m == one.rows[0].error.position_m);
      CHECK(cv.held_out.rows[i].error.orientation_rad == one.rows[0].error.orientation_rad);
    }
  }
  for (const RowValidation& row : cv.held_out.rows) position.push_back(row.error.position_m);
  double sum = 0.0, max = 0.0;
  for (double e : position) sum += e, max = std::max(max, e);
  REQUIRE(cv.held_out.position);
  CHECK(cv.held_out.position->mean == Approx(sum / position.size()).epsilon(1e-12));
  CHECK(cv.held_out.position->max == max);
  // Held-out errors near the noise floor (~1e-5 m here), far below the nominal's (~mm).
  CHECK(cv.held_out.position->mean < 2e-5);
}

TEST_CASE("Inputs files: ids and q columns, pose columns ignored, faults located",
          "[cross-validation][csv]") {
  const std::vector<InputRow> rows = ParseInputsCsv(
      "\xEF\xBB\xBF# c\r\nq2, id ,q1,qw,x\r\n0.5,a,-1e-3,oops,\r\n\r\n+2,b b,0,,\n", "q.csv", 2);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].id == "a");
  CHECK(rows[0].inputs[0] == -1e-3);
  CHECK(rows[0].inputs[1] == 0.5);
  CHECK(rows[0].line == 3);
  CHECK(rows[1].id == "b b");
  CHECK(rows[1].inputs[1] == 2.0);
  CHECK(rows[1].line == 5);
  const std::vector<InputRow> numbered = ParseInputsCsv("q1\n1\n2\n", "n.csv", 1);
  REQUIRE(numbered.size() == 2);
  CHECK(numbered[1].id == "2");
  auto fails = [](const std::string& text, const std::string& where) {
    CHECK_THROWS_WITH(ParseInputsCsv(text, "f.csv", 2), Catch::StartsWith(where));
  };
  fails("q1,q2\n1,x\n", "f.csv:2:3: column 'q2'");
  fails("q1,q2\n1,inf\n", "f.csv:2:3: column 'q2': non-finite");
  fails("q1,q2\n1,1e999\n", "f.csv:2:3: column 'q2': value '1e999' is out of range");
  fails("q1,q2\n-+1,0\n", "f.csv:2:1: column 'q1'");
  fails("q1,q2,q3\n", "f.csv:1:7: unknown column 'q3'");
  fails("q1\n1\n", "f.csv:1:1: missing column 'q2'");
  fails("q1,q2\n1,2,3\n", "f.csv:2:5: expected 2 fields");
  fails("q1,q2\n", "f.csv: no data rows");
  fails("", "f.csv: no header");
  fails("id,q1,q2\n\xff,1,2\n", "f.csv:2:1: column 'id'");
}
