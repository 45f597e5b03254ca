#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command_support.h"
#include "commands.h"
#include "fit_report.h"
#include "held_out_errors.h"
#include "json_numbers.h"
#include "measurement_input.h"
#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/identifiability.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/thread_pool.h"
#include "report_record.h"
#include "robust_options.h"

namespace pkmcal::app {
namespace {

// The contract's `calibrate --report` object.
nlohmann::json ReportJson(const std::string& mechanism, const std::string& optimizer,
                          const CalibrationResult& result) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageReport& stage : result.stages) {
    nlohmann::json limbs = nlohmann::json::array();
    for (const SubProblemReport& part : stage.parts) {
      nlohmann::json std_dev = nlohmann::json::object();
      for (const auto& [block, values] : part.std_dev_by_block) {
        std_dev[block] = FiniteJsonArray(Eigen::Map<const Eigen::VectorXd>(
            values.data(), static_cast<Eigen::Index>(values.size())));
      }
      limbs.push_back({{"limb", part.limb},
                       {"iterations", part.summary.iterations},
                       {"evaluations", part.summary.evaluations},
                       {"termination", part.summary.TerminationText()},
                       {"rms_history_m", part.summary.rms_history},
                       {"rms_m", part.summary.final_rms()},
                       {"std_dev", std_dev},
                       {"singular_values", FiniteJsonArray(part.analysis.singular_values)},
                       {"condition", FiniteJson(part.analysis.condition)},
                       {"scaled_condition", FiniteJson(part.analysis.scaled_condition)},
                       {"residuals", part.analysis.num_residuals},
                       {"parameters", part.analysis.parameter_names}});
    }
    stages.push_back({{"name", stage.name}, {"limbs", limbs}});
  }
  nlohmann::json matrix = nlohmann::json::array();
  for (Eigen::Index i = 0; i < result.covariance.matrix.rows(); ++i) {
    matrix.push_back(FiniteJsonArray(result.covariance.matrix.row(i).transpose()));
  }
  return {{"mechanism", mechanism},
          {"optimizer", optimizer},
          {"stages", stages},
          {"covariance", {{"parameters", result.covariance.parameters}, {"matrix", matrix}}}};
}

}  // namespace

int RunCalibrate(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
                 const CalibrateOptions& options) {
  // A bad optimizer name is a usage error before any file is read or written.
  const std::unique_ptr<Optimizer> optimizer = optimizers.Create(options.optimizer);
  const RobustRequest robust{options.robust, options.loss, options.loss_scale};
  const std::shared_ptr<const RobustLoss> loss = CheckRobustRequest(robust);
  const BlockChoices choices = ParseBlockChoices(options);
  const std::optional<TrackerNoise> noise = ParseTrackerNoise(options);
  VerdictOptions verdict_options;
  if (!options.sd_tolerance.empty()) {
    verdict_options.sd_tolerance = PositiveOption("--sd-tolerance", options.sd_tolerance);
  }
  // Outputs that cannot be written, or clash with each other or an input, fail before the fit.
  const std::vector<std::string> inputs =
      CommandInputs(mechanisms, {options.model, options.data, options.validate});
  CheckOutputs({options.out, options.report}, inputs);
  const LoadedModel model = LoadModel(mechanisms, options.model);
  auto data = std::make_shared<MeasurementSet>(
      ReadMeasurementsShowingProgress(options.data, model.mechanism->num_actuators()));
  // A bad held-out file or fold count fails before the fit.
  std::optional<MeasurementSet> held_out;
  if (!options.validate.empty()) {
    held_out = ReadMeasurementsShowingProgress(options.validate, model.mechanism->num_actuators());
  }
  CheckCrossValidationFolds(options.cross_validate, data->rows.size());
  CalibrationOptions calibration_options;
  // The whole plan unless --seed-only (--refine changes nothing).
  calibration_options.refine = !options.seed_only;
  calibration_options.gains = options.gains;
  if (options.threads < 1 || options.threads > kMaxThreads) {
    throw UsageError(fmt::format("--threads: {} is outside [1, {}]", options.threads, kMaxThreads));
  }
  PlanRunOptions run_options;
  // A sub-problem that did not converge ends the calibration at its stage (the later stages
  // would start from whatever it left), unless the user keeps such a model.
  run_options.stop_unconverged = !options.keep_unconverged;
  run_options.choices = choices;
  run_options.covariance = !options.report.empty();  // the report's covariance
  if (noise) {  // the declared pose noise of pose-form rows (docs/uncertainty.md)
    run_options.pose_form_noise.sigma = noise->sigma;
    run_options.pose_form_noise.sigma_rad = noise->sigma_rad;
  }
  std::unique_ptr<ThreadPool> pool;
  if (options.threads > 1) {
    pool = std::make_unique<ThreadPool>(options.threads - 1);  // the caller works too
    run_options.pool = pool.get();
  }
  // Every calibration of the run -- the model, and each cross-validation fold -- is robust
  // (or robustly weighted) as requested.
  auto calibrate_as_requested = [&](std::shared_ptr<const MeasurementSet> rows) {
    try {
      return CalibrateAsRequested(robust, loss, *model.mechanism, rows, *optimizer,
                                  calibration_options, run_options);
    } catch (const ConvergenceError& e) {
      throw ConvergenceError(std::string(e.what()) +
                             " (--keep-unconverged writes the model all the same)");
    } catch (const DegenerateDataError& e) {  // structural, or the data's (identifiability.h)
      throw DegenerateDataError(
          ClassifyDegeneracy(e.what(), *model.mechanism, calibration_options, run_options,
                             mechanisms.Find(model.file.mechanism()).default_input_range));
    }
  };
  auto calibrate = [&](std::shared_ptr<const MeasurementSet> rows) {
    return std::move(calibrate_as_requested(std::move(rows)).calibration);
  };
  RobustOutcome outcome = calibrate_as_requested(data);
  Calibration& calibration = outcome.calibration;

  // A failed sub-problem (non-finite values) leaves no model to write, kept or not.
  for (const StageReport& stage : calibration.result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      if (part.summary.termination == Termination::kFailure) {
        throw ConvergenceError(fmt::format("stage '{}', {}: {} {}", stage.name, part.label,
                                           optimizer->Name(), part.summary.TerminationText()));
      }
      if (!part.summary.converged()) {  // only with --keep-unconverged
        std::fprintf(stderr, "pkmcal: warning: stage '%s', %s: %s did not converge (%s); kept\n",
                     stage.name.c_str(), part.label.c_str(), optimizer->Name().c_str(),
                     part.summary.TerminationText().c_str());
      }
    }
  }
  // The model must assemble the rows it was identified from.
  if (const std::string fault = IdentifiedModelFault(*calibration.identified, *data);
      !fault.empty()) {
    if (!options.keep_unconverged) {
      throw ConvergenceError(fault + " (--keep-unconverged writes it all the same)");
    }
    std::fprintf(stderr, "pkmcal: warning: %s; kept\n", fault.c_str());
  }

  // Held-out errors: of the identified model on --validate's rows, and the K-fold estimate.
  const HeldOutErrors held_out_errors =
      EstimateHeldOutErrors(*calibration.identified, *data, held_out, options, calibrate);
  // The fit verdict (docs/fit-verdict.md); pose-form data need --sigma-rad for it.
  if (noise && (data->form == MeasurementForm::kPoints || noise->sigma_rad > 0.0)) {
    ExpectResidualVariances(*model.mechanism, *data, calibration_options, *noise,
                            calibration.result);
    verdict_options.noise_declared = true;
  } else if (noise) {
    verdict_options.noise_note =
        "pose-form data: declare the orientation noise too (--sigma-rad); the residuals' "
        "scale is not tested";
  }
  const FitVerdict verdict = AssessFit(calibration.result, *data, verdict_options);
  for (const PriorTension& tension : verdict.tensions) {
    std::fprintf(stderr,
                 "pkmcal: warning: stage '%s', limb %d: %s lies %.3g sigma from its prior's "
                 "centre: the data pull hard against the prior\n",
                 tension.where.stage.c_str(), tension.where.limb, tension.prior.block.c_str(),
                 tension.prior.pull);
  }

  ModelWriter identified;
  calibration.identified->WriteIdentified(identified);
  ModelWriter provenance;
  provenance.Set("data", Printable(options.data, options.data.size()));
  provenance.Set("rows", static_cast<double>(data->rows.size()));
  provenance.Set("optimizer", optimizer->Name());
  provenance.Set("refine", calibration_options.refine ? "yes" : "no");
  provenance.Set("plan", options.seed_only ? "seed-only" : "whole");
  if (options.gains) provenance.Set("gains", "identified");
  if (outcome.screened) provenance.Set("rows_used", static_cast<double>(outcome.rows_used));
  const ModelFile out = model.file.WithIdentified(std::move(identified))
                            .WithExtra("calibration", std::move(provenance));
  std::string report;
  if (!options.report.empty()) {
    nlohmann::json json =
        ReportJson(model.mechanism->name(), optimizer->Name(), calibration.result);
    AddHeldOutErrors(held_out_errors, json);
    if (outcome.screened) {
      json["outliers"] = OutliersJson(outcome.outliers);
      json["rows_used"] = outcome.rows_used;
    }
    json["fit"] = FitJson(verdict, calibration.result, noise);
    json["not_identified"] = calibration.not_identified;
    AddParametersAndResiduals(*model.mechanism, data, calibration_options, calibration.result,
                              json);
    report = OutputJson(json, 2) + "\n";
  }
  WriteOutputs({{options.out, out.Format()}, {options.report, report}}, inputs);
  if (const std::string line = OutlierLine(robust, outcome, static_cast<int>(data->rows.size()));
      !line.empty()) {
    std::fprintf(stderr, "%s\n", line.c_str());
  }

  fmt::print("calibrated {} from {} rows of {} with {}\n", model.mechanism->name(),
             data->rows.size(), options.data, optimizer->Name());
  fmt::print("{:<18}{:>6}{:>12}{:>16}{:>16}{:>14}\n", "stage", "limb", "iterations",
             "start rms [m]", "final rms [m]", "condition");
  for (const StageReport& stage : calibration.result.stages) {
    for (const SubProblemReport& part : stage.parts) {
      fmt::print("{:<18}{:>6}{:>12}{:>16.4e}{:>16.4e}{:>14.3e}{}\n", stage.name, part.limb,
                 part.summary.iterations, part.summary.rms_history.front(),
                 part.summary.final_rms(), part.analysis.condition,
                 part.summary.converged() ? "" : "  (" + part.summary.TerminationText() + ")");
    }
  }
  if (!calibration.not_identified.empty()) {
    fmt::print(
        "not identified, kept at the model's values (the plan estimates them in no "
        "stage): {}\n",
        fmt::join(calibration.not_identified, ", "));
  }
  PrintHeldOutErrors(held_out_errors, options);
  if (const std::string gains = GainSummary(*calibration.identified, calibration.result);
      !gains.empty()) {
    fmt::print("gains: {}\n", gains);
  }
  for (const std::string& line : VerdictLines(verdict)) fmt::print("{}\n", line);
  fmt::print("wrote {}{}\n", options.out, report.empty() ? "" : " and " + options.report);
  return 0;
}

}  // namespace pkmcal::app
