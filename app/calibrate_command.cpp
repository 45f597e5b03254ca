#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command_support.h"
#include "commands.h"
#include "fit_report.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/thread_pool.h"

namespace pkmcal::app {
namespace {

nlohmann::json Numbers(const Eigen::VectorXd& v) {
  nlohmann::json array = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    array.push_back(std::isfinite(v[i]) ? nlohmann::json(v[i]) : nlohmann::json(nullptr));
  }
  return array;
}

nlohmann::json Finite(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

// The contract's `calibrate --report` object.
nlohmann::json ReportJson(const std::string& mechanism, const std::string& optimizer,
                          const CalibrationResult& result) {
  nlohmann::json stages = nlohmann::json::array();
  for (const StageReport& stage : result.stages) {
    nlohmann::json limbs = nlohmann::json::array();
    for (const SubProblemReport& part : stage.parts) {
      nlohmann::json std_dev = nlohmann::json::object();
      for (const auto& [block, values] : part.std_dev_by_block) {
        std_dev[block] = Numbers(Eigen::Map<const Eigen::VectorXd>(
            values.data(), static_cast<Eigen::Index>(values.size())));
      }
      limbs.push_back({{"limb", part.limb},
                       {"iterations", part.summary.iterations},
                       {"evaluations", part.summary.evaluations},
                       {"termination", part.summary.TerminationText()},
                       {"rms_history_m", part.summary.rms_history},
                       {"rms_m", part.summary.final_rms()},
                       {"std_dev", std_dev},
                       {"singular_values", Numbers(part.analysis.singular_values)},
                       {"condition", Finite(part.analysis.condition)},
                       {"scaled_condition", Finite(part.analysis.scaled_condition)},
                       {"residuals", part.analysis.num_residuals},
                       {"parameters", part.analysis.parameter_names}});
    }
    stages.push_back({{"name", stage.name}, {"limbs", limbs}});
  }
  return {{"mechanism", mechanism}, {"optimizer", optimizer}, {"stages", stages}};
}

}  // namespace

int RunCalibrate(const MechanismRegistry& mechanisms, const OptimizerRegistry& optimizers,
                 const CalibrateOptions& options) {
  // A bad optimizer name is a usage error before any file is read or written.
  const std::unique_ptr<Optimizer> optimizer = optimizers.Create(options.optimizer);
  const BlockChoices choices = ParseBlockChoices(options);
  const std::optional<TrackerNoise> noise = ParseTrackerNoise(options);
  VerdictOptions verdict_options;
  if (!options.sd_tolerance.empty()) {
    verdict_options.sd_tolerance = PositiveOption("--sd-tolerance", options.sd_tolerance);
  }
  // Outputs that cannot be written, or clash with each other or an input, fail before the fit.
  const std::vector<std::string> inputs = CommandInputs(mechanisms, {options.model, options.data});
  CheckOutputs({options.out, options.report}, inputs);
  const LoadedModel model = LoadModel(mechanisms, options.model);
  auto data = std::make_shared<MeasurementSet>(
      ReadMeasurementCsv(options.data, model.mechanism->num_actuators()));
  CalibrationOptions calibration_options;
  calibration_options.refine = options.refine;
  if (options.threads < 1 || options.threads > kMaxThreads) {
    throw UsageError(fmt::format("--threads: {} is outside [1, {}]", options.threads, kMaxThreads));
  }
  PlanRunOptions run_options;
  // A sub-problem that did not converge ends the calibration at its stage (the later stages
  // would start from whatever it left), unless the user keeps such a model.
  run_options.stop_unconverged = !options.keep_unconverged;
  run_options.choices = choices;
  std::unique_ptr<ThreadPool> pool;
  if (options.threads > 1) {
    pool = std::make_unique<ThreadPool>(options.threads - 1);  // the caller works too
    run_options.pool = pool.get();
  }
  Calibration calibration = [&] {
    try {
      return Calibrate(*model.mechanism, data, *optimizer, calibration_options, run_options);
    } catch (const ConvergenceError& e) {
      throw ConvergenceError(std::string(e.what()) +
                             " (--keep-unconverged writes the model all the same)");
    }
  }();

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
  provenance.Set("refine", options.refine ? "yes" : "no");
  const ModelFile out = model.file.WithIdentified(std::move(identified))
                            .WithExtra("calibration", std::move(provenance));
  std::string report;
  if (!options.report.empty()) {
    nlohmann::json json =
        ReportJson(model.mechanism->name(), optimizer->Name(), calibration.result);
    json["fit"] = FitJson(verdict, calibration.result, noise);
    report = OutputJson(json, 2) + "\n";
  }
  WriteOutputs({{options.out, out.Format()}, {options.report, report}}, inputs);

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
  for (const std::string& line : VerdictLines(verdict)) fmt::print("{}\n", line);
  // The seed's two steps fix each joint's position in step 1; below ~1000 rows the joint
  // refinement still improves orientation markedly (docs/benchmarks.md: on 108 rows 6.7e-5
  // -> 4.1e-5 rad against a 3.9e-5 floor; on 32 rows up to 5x). Say so where it applies.
  if (!options.refine && data->rows.size() < 1000) {
    CalibrationOptions refine;
    refine.refine = true;
    if (model.mechanism->MakeCalibrationPlan(data, refine)->stages().size() >
        calibration.result.stages.size()) {
      fmt::print(
          "note: on {} rows the two steps alone leave the joint positions weakly determined; "
          "--refine fits each limb jointly (docs/benchmarks.md)\n",
          data->rows.size());
    }
  }
  fmt::print("wrote {}{}\n", options.out, report.empty() ? "" : " and " + options.report);
  return 0;
}

}  // namespace pkmcal::app
