// `pkmcal monte-carlo`: how good a calibration with a given pose plan will be, and whether its
// predicted uncertainty can be trusted, before the tracker arrives (docs/uncertainty.md,
// "Checking a plan before measuring"). A known true machine is measured at the plan's rows
// with fresh noise per draw (`simulate`'s code), calibrated from the nominal (`calibrate`'s),
// its pose sigma predicted at the check rows (`predict`'s) and its actual error there measured
// against the truth (`validate`'s). Each draw goes through the files those commands write, in
// memory, so a draw is what the four commands would give.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>

#include "command_support.h"
#include "commands.h"
#include "json_numbers.h"
#include "pkmcal/framework/calibration.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/inputs_csv.h"
#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/optimizer_registry.h"
#include "pkmcal/framework/pose_error.h"
#include "pkmcal/framework/pose_uncertainty.h"
#include "progress.h"
#include "report_covariance.h"
#include "robust_options.h"
#include "simulated_files.h"

namespace pkmcal::app {
namespace {

// One draw's outcome: the means over the check rows of the squared predicted sigmas and of the
// squared and plain actual errors, or why it failed.
struct DrawResult {
  std::uint64_t seed = 0;
  std::string failure;  // empty: the draw completed
  double predicted_p2 = 0, predicted_o2 = 0;
  double actual_p2 = 0, actual_o2 = 0, actual_p = 0, actual_o = 0;
};

// Of x_d (predicted mean squares) and y_d (actual mean squares) over the draws: the ratio
// sqrt(mean x / mean y) and its standard error by the delta method, the draws being the
// independent samples (the rows of one draw share its parameter error). With x constant it is
// se(RMS_y) / RMS_y = se(mean y) / (2 mean y), times the ratio.
struct RatioEstimate {
  double predicted_rms = 0, actual_rms = 0, ratio = 0, ratio_se = 0;
};
RatioEstimate EstimateRatio(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (size_t d = 0; d < x.size(); ++d) {
    mx += x[d];
    my += y[d];
  }
  mx /= n;
  my /= n;
  double vx = 0, vy = 0, cxy = 0;
  for (size_t d = 0; d < x.size(); ++d) {
    vx += (x[d] - mx) * (x[d] - mx);
    vy += (y[d] - my) * (y[d] - my);
    cxy += (x[d] - mx) * (y[d] - my);
  }
  vx /= n - 1;
  vy /= n - 1;
  cxy /= n - 1;
  RatioEstimate r;
  r.predicted_rms = std::sqrt(mx);
  r.actual_rms = std::sqrt(my);
  r.ratio = r.predicted_rms / r.actual_rms;
  const double log_variance = 0.25 * (vx / (mx * mx) + vy / (my * my) - 2.0 * cxy / (mx * my)) / n;
  r.ratio_se = r.ratio * std::sqrt(std::max(log_variance, 0.0));
  return r;
}

// Mean and its standard error over the draws.
std::pair<double, double> MeanAndError(const std::vector<double>& x) {
  const auto n = static_cast<double>(x.size());
  double mean = 0, square = 0;
  for (double v : x) mean += v;
  mean /= n;
  for (double v : x) square += (v - mean) * (v - mean);
  return {mean, std::sqrt(square / (n - 1) / n)};
}

// The draws' seeds: the outputs of a 64-bit Mersenne twister seeded with K, so that runs with
// different K share no draw (`simulate --seed` of draw i reproduces its measurements).
std::vector<std::uint64_t> DrawSeeds(unsigned long long seed, int draws) {
  std::mt19937_64 engine(seed);
  std::vector<std::uint64_t> seeds(static_cast<size_t>(draws));
  for (std::uint64_t& s : seeds) s = engine();
  return seeds;
}

// The covariance as `predict` reads it from the report `calibrate --report` writes.
ParameterCovariance CovarianceAsReported(const ParameterCovariance& covariance,
                                         const std::string& mechanism) {
  nlohmann::json matrix = nlohmann::json::array();
  for (Eigen::Index i = 0; i < covariance.matrix.rows(); ++i) {
    matrix.push_back(FiniteJsonArray(covariance.matrix.row(i).transpose()));
  }
  const nlohmann::json report = {
      {"mechanism", mechanism},
      {"covariance", {{"parameters", covariance.parameters}, {"matrix", matrix}}}};
  return CovarianceFromReport(nlohmann::json::parse(report.dump()), "the draw's report", mechanism);
}

}  // namespace

int RunMonteCarlo(const MechanismRegistry& registry, const OptimizerRegistry& optimizers,
                  const MonteCarloOptions& options) {
  if (options.form != "pose" && options.form != "points") {
    throw UsageError(fmt::format("--form: '{}' is neither 'pose' nor 'points'", options.form));
  }
  if (options.draws < 2) {
    throw UsageError(fmt::format("--draws: {} is below 2 (the spread needs two)", options.draws));
  }
  if (!(std::isfinite(options.noise) && options.noise >= 0.0)) {
    throw UsageError("--noise: must be a finite number >= 0 (metres)");
  }
  if (options.noise == 0.0) {
    throw UsageError(
        "--noise 0: noise-free draws are all alike and the covariance, scaled by the noise the "
        "residuals show, is degenerate; give the tracker's noise per reflector coordinate (m)");
  }
  const std::unique_ptr<Optimizer> optimizer = optimizers.Create("gauss-newton");
  const LoadedModel nominal = LoadModel(registry, options.model);
  const LoadedModel truth = LoadModel(registry, options.truth);
  const std::string mechanism = nominal.mechanism->name();
  if (truth.mechanism->name() != mechanism) {
    throw InputError(fmt::format("{}: a {} model, but {} is a {} model", options.truth,
                                 truth.mechanism->name(), options.model, mechanism));
  }
  const int actuators = nominal.mechanism->num_actuators();
  const std::vector<InputRow> plan_rows = ReadInputsCsv(options.inputs, actuators);
  const std::string& check_file = options.check.empty() ? options.inputs : options.check;
  const std::vector<InputRow> check_rows =
      options.check.empty() ? plan_rows : ReadInputsCsv(options.check, actuators);
  const double range = registry.Find(mechanism).default_input_range;  // unused with inputs

  // The truth at the check rows: `simulate --model TRUE --inputs C --noise 0 --form pose`.
  SimulateOptions exact_options;
  exact_options.model = options.truth;
  exact_options.inputs = check_file;
  exact_options.form = "pose";
  const SimulatedFiles exact_files = SimulateFiles(truth, exact_options, range, check_rows);
  if (exact_files.rows == 0) {
    throw InputError(fmt::format("{}: the true machine ({}) reaches none of its {} rows",
                                 check_file, options.truth, check_rows.size()));
  }
  const MeasurementSet exact = ParseMeasurementCsv(exact_files.out, check_file, actuators);
  std::vector<Eigen::VectorXd> check_inputs;
  for (const Measurement& row : exact.rows) check_inputs.push_back(row.inputs);

  CalibrationOptions calibration_options;
  calibration_options.refine = !options.seed_only;
  PlanRunOptions run_options;
  run_options.stop_unconverged = true;  // as `calibrate` without --keep-unconverged
  run_options.covariance = true;        // as `calibrate --report`

  const std::vector<std::uint64_t> seeds = DrawSeeds(options.seed, options.draws);
  std::vector<DrawResult> draws;
  int plan_skipped = 0;
  Progress progress("monte-carlo");
  for (int d = 0; d < options.draws; ++d) {
    progress.Update("draw", d + 1, options.draws);
    DrawResult& draw = draws.emplace_back();
    draw.seed = seeds[static_cast<size_t>(d)];
    try {
      // `simulate --model TRUE --inputs Q --noise S --form F --seed k`, read as `calibrate` reads
      // it.
      SimulateOptions simulate;
      simulate.model = options.truth;
      simulate.inputs = options.inputs;
      simulate.form = options.form;
      simulate.noise = options.noise;
      simulate.seed = draw.seed;
      const SimulatedFiles files = SimulateFiles(truth, simulate, range, plan_rows);
      plan_skipped = files.skipped;
      if (files.rows == 0) throw Error("the true machine reaches none of the plan's rows");
      auto data = std::make_shared<MeasurementSet>(
          ParseMeasurementCsv(files.out, options.inputs, actuators));
      // `calibrate` (no --keep-unconverged): a failed or unconverged sub-problem, or a model
      // that fails the rows it came from, ends the draw.
      Calibration calibration = CalibrateAsRequested({}, nullptr, *nominal.mechanism, data,
                                                     *optimizer, calibration_options, run_options)
                                    .calibration;
      for (const StageReport& stage : calibration.result.stages) {
        for (const SubProblemReport& part : stage.parts) {
          if (!part.summary.converged()) {
            throw Error(fmt::format("stage '{}', {}: {} {}", stage.name, part.label,
                                    optimizer->Name(), part.summary.TerminationText()));
          }
        }
      }
      if (const std::string fault = IdentifiedModelFault(*calibration.identified, *data);
          !fault.empty()) {
        throw Error(fault);
      }
      // The model file and the report's covariance as `predict` and `validate` read them.
      ModelWriter identified;
      calibration.identified->WriteIdentified(identified);
      const ModelFile file = ModelFile::Parse(
          nominal.file.WithIdentified(std::move(identified)).Format(), "the draw's model");
      const std::unique_ptr<Mechanism> calibrated = CreateMechanism(registry, file);
      const ParameterCovariance covariance =
          CovarianceAsReported(calibration.result.covariance, mechanism);
      const std::vector<PoseSigma> sigmas =
          PredictPoseSigmas(*calibrated, covariance, check_inputs);
      const ValidationReport errors = ValidateModel(*calibrated, exact);
      for (size_t i = 0; i < exact.rows.size(); ++i) {
        if (!sigmas[i].converged || !errors.rows[i].converged) {
          throw Error(fmt::format("forward kinematics of the calibrated machine failed at row '{}'",
                                  exact.rows[i].id));
        }
        const double p = errors.rows[i].error.position_m, o = errors.rows[i].error.orientation_rad;
        draw.predicted_p2 += sigmas[i].position_m * sigmas[i].position_m;
        draw.predicted_o2 += sigmas[i].orientation_rad * sigmas[i].orientation_rad;
        draw.actual_p2 += p * p;
        draw.actual_o2 += o * o;
        draw.actual_p += p;
        draw.actual_o += o;
      }
      const auto rows = static_cast<double>(exact.rows.size());
      for (double* v : {&draw.predicted_p2, &draw.predicted_o2, &draw.actual_p2, &draw.actual_o2,
                        &draw.actual_p, &draw.actual_o}) {
        *v /= rows;
      }
    } catch (const Error& e) {
      draw.failure = e.what();
    }
  }
  progress.Clear();

  std::vector<double> pp, po, ap, ao, mp, mo;
  std::vector<const DrawResult*> failed;
  for (const DrawResult& draw : draws) {
    if (!draw.failure.empty()) {
      failed.push_back(&draw);
      continue;
    }
    pp.push_back(draw.predicted_p2);
    po.push_back(draw.predicted_o2);
    ap.push_back(draw.actual_p2);
    ao.push_back(draw.actual_o2);
    mp.push_back(draw.actual_p);
    mo.push_back(draw.actual_o);
  }
  if (pp.size() < 2) {
    const auto first = static_cast<size_t>(failed.front() - draws.data());
    throw Error(fmt::format("{} of {} draws failed, first draw {} (seed {}): {}", failed.size(),
                            draws.size(), first + 1, failed.front()->seed,
                            failed.front()->failure));
  }
  const RatioEstimate position = EstimateRatio(pp, ap), orientation = EstimateRatio(po, ao);
  const auto [mean_p, mean_p_se] = MeanAndError(mp);
  const auto [mean_o, mean_o_se] = MeanAndError(mo);
  const int check_skipped = exact_files.skipped;

  if (options.json) {
    nlohmann::json failures = nlohmann::json::array();
    for (const DrawResult* draw : failed) {
      failures.push_back(
          {{"draw", draw - draws.data() + 1}, {"seed", draw->seed}, {"error", draw->failure}});
    }
    nlohmann::json out = {{"mechanism", mechanism},
                          {"draws", draws.size()},
                          {"failed_draws", failed.size()},
                          {"failed", failures},
                          {"plan_rows", plan_rows.size() - static_cast<size_t>(plan_skipped)},
                          {"rows", exact.rows.size()},
                          {"unreachable_check_rows", check_skipped},
                          {"position",
                           {{"predicted_rms_m", FiniteJson(position.predicted_rms)},
                            {"actual_rms_m", FiniteJson(position.actual_rms)},
                            {"actual_mean_m", FiniteJson(mean_p)},
                            {"actual_mean_se_m", FiniteJson(mean_p_se)},
                            {"ratio", FiniteJson(position.ratio)},
                            {"ratio_se", FiniteJson(position.ratio_se)}}},
                          {"orientation",
                           {{"predicted_rms_rad", FiniteJson(orientation.predicted_rms)},
                            {"actual_rms_rad", FiniteJson(orientation.actual_rms)},
                            {"actual_mean_rad", FiniteJson(mean_o)},
                            {"actual_mean_se_rad", FiniteJson(mean_o_se)},
                            {"ratio", FiniteJson(orientation.ratio)},
                            {"ratio_se", FiniteJson(orientation.ratio_se)}}}};
    if (options.per_draw) {
      nlohmann::json list = nlohmann::json::array();
      for (size_t d = 0; d < draws.size(); ++d) {
        const DrawResult& draw = draws[d];
        const bool ok = draw.failure.empty();
        auto value = [&](double v) { return ok ? FiniteJson(v) : nlohmann::json(nullptr); };
        list.push_back({{"draw", d + 1},
                        {"seed", draw.seed},
                        {"position_predicted_rms_m", value(std::sqrt(draw.predicted_p2))},
                        {"position_actual_rms_m", value(std::sqrt(draw.actual_p2))},
                        {"position_actual_mean_m", value(draw.actual_p)},
                        {"orientation_predicted_rms_rad", value(std::sqrt(draw.predicted_o2))},
                        {"orientation_actual_rms_rad", value(std::sqrt(draw.actual_o2))},
                        {"orientation_actual_mean_rad", value(draw.actual_o)}});
      }
      out["per_draw"] = list;
    }
    fmt::print("{}\n", OutputJson(out, 2));
    return 0;
  }
  fmt::print(
      "monte-carlo: {} from {}, {} draws of the {} rows of {} (noise {} m, {} form, {}), errors "
      "against {} at the {} rows of {}\n",
      mechanism, options.model, draws.size(), plan_rows.size() - static_cast<size_t>(plan_skipped),
      options.inputs, options.noise, options.form, options.seed_only ? "seed-only" : "whole plan",
      options.truth, exact.rows.size(), check_file);
  if (plan_skipped > 0 || check_skipped > 0) {
    fmt::print("  unreachable by the true machine, left out: {} plan rows, {} check rows\n",
               plan_skipped, check_skipped);
  }
  fmt::print("  failed draws: {}\n", failed.size());
  for (const DrawResult* draw : failed) {
    fmt::print("    draw {} (seed {}): {}\n", draw - draws.data() + 1, draw->seed, draw->failure);
  }
  fmt::print(
      "  position     predicted rms {:.4e} m    actual rms {:.4e} m    actual mean {:.4e} m "
      "(se {:.2e})    ratio {:.3f} (se {:.3f})\n",
      position.predicted_rms, position.actual_rms, mean_p, mean_p_se, position.ratio,
      position.ratio_se);
  fmt::print(
      "  orientation  predicted rms {:.4e} rad  actual rms {:.4e} rad  actual mean {:.4e} rad "
      "(se {:.2e})  ratio {:.3f} (se {:.3f})\n",
      orientation.predicted_rms, orientation.actual_rms, mean_o, mean_o_se, orientation.ratio,
      orientation.ratio_se);
  return 0;
}

}  // namespace pkmcal::app
