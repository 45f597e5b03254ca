#include "pkmcal/framework/calibration_plan.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/strong_components.hpp>
#include <cmath>
#include <map>
#include <set>

#include "pkmcal/framework/thread_pool.h"

namespace pkmcal {
namespace {

using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;

// Edges run from a stage to the stages that depend on it.
Graph BuildGraph(const std::vector<Stage>& stages, const std::map<std::string, int>& index) {
  Graph graph(stages.size());
  for (size_t i = 0; i < stages.size(); ++i) {
    for (const std::string& dependency : stages[i].depends_on) {
      boost::add_edge(index.at(dependency), static_cast<int>(i), graph);
    }
  }
  return graph;
}

}  // namespace

void CalibrationPlan::Validate() const {
  std::map<std::string, int> index;
  for (size_t i = 0; i < stages_.size(); ++i) {
    if (!index.emplace(stages_[i].name, static_cast<int>(i)).second) {
      throw PlanError(fmt::format("plan: two stages are named '{}'", stages_[i].name));
    }
    if (!stages_[i].build) {
      throw PlanError(fmt::format("plan: stage '{}' has no builder", stages_[i].name));
    }
  }
  for (const Stage& stage : stages_) {
    for (const std::string& dependency : stage.depends_on) {
      if (!index.count(dependency)) {
        throw PlanError(fmt::format("plan: stage '{}' depends on '{}', which is not a stage",
                                    stage.name, dependency));
      }
    }
  }
  const Graph graph = BuildGraph(stages_, index);
  std::vector<int> component(stages_.size());
  const int components = boost::strong_components(
      graph,
      boost::make_iterator_property_map(component.begin(), boost::get(boost::vertex_index, graph)));
  std::map<int, std::vector<std::string>> members;
  for (size_t i = 0; i < stages_.size(); ++i) members[component[i]].push_back(stages_[i].name);
  for (size_t i = 0; i < stages_.size(); ++i) {
    const bool self_loop =
        std::count(stages_[i].depends_on.begin(), stages_[i].depends_on.end(), stages_[i].name) > 0;
    if (members[component[i]].size() > 1 || self_loop) {
      throw PlanError(fmt::format("plan: the stages {} depend on each other in a cycle",
                                  fmt::join(members[component[i]], ", ")));
    }
  }
  (void)components;
  // Every consumed block comes from the initial values or a stage the consumer depends on.
  for (const Stage& stage : stages_) {
    std::set<int> ancestors;
    std::vector<int> pending;
    for (const std::string& d : stage.depends_on) pending.push_back(index.at(d));
    while (!pending.empty()) {
      const int a = pending.back();
      pending.pop_back();
      if (!ancestors.insert(a).second) continue;
      for (const std::string& d : stages_[a].depends_on) pending.push_back(index.at(d));
    }
    for (const std::string& block : stage.consumes) {
      bool produced = initial_.Has(block);
      for (int a : ancestors) {
        const auto& p = stages_[a].produces;
        produced = produced || std::find(p.begin(), p.end(), block) != p.end();
      }
      if (!produced) {
        throw PlanError(
            fmt::format("plan: stage '{}' reads block '{}', which neither the "
                        "initial values nor a stage it depends on produces",
                        stage.name, block));
      }
    }
  }
}

std::vector<int> CalibrationPlan::Order() const {
  Validate();
  std::map<std::string, int> index;
  for (size_t i = 0; i < stages_.size(); ++i) index[stages_[i].name] = static_cast<int>(i);
  const Graph graph = BuildGraph(stages_, index);
  // Kahn's algorithm over the graph, always taking the earliest-declared ready stage, so that
  // independent stages keep their declaration order.
  std::vector<int> in_degree(stages_.size(), 0);
  for (auto [e, end] = boost::edges(graph); e != end; ++e) ++in_degree[boost::target(*e, graph)];
  std::set<int> ready;
  for (size_t i = 0; i < stages_.size(); ++i) {
    if (in_degree[i] == 0) ready.insert(static_cast<int>(i));
  }
  std::vector<int> order;
  while (!ready.empty()) {
    const int next = *ready.begin();
    ready.erase(ready.begin());
    order.push_back(next);
    for (auto [e, end] = boost::out_edges(next, graph); e != end; ++e) {
      const int child = static_cast<int>(boost::target(*e, graph));
      if (--in_degree[child] == 0) ready.insert(child);
    }
  }
  return order;
}

namespace {

std::vector<std::pair<std::string, std::vector<double>>> GroupByBlock(
    const LeastSquaresProblem& problem, const Eigen::VectorXd& values) {
  std::vector<std::pair<std::string, std::vector<double>>> grouped;
  int offset = 0;
  for (const std::string& name : problem.FreeBlocks()) {
    const int n = problem.store().Get(name).manifold->TangentSize();
    std::vector<double> part;
    for (int k = 0; k < n && offset + k < values.size(); ++k) part.push_back(values[offset + k]);
    grouped.emplace_back(name, std::move(part));
    offset += n;
  }
  return grouped;
}

// "identify.csv:19: row 'r17'" for residual `index` of `problem`, when the residual's term
// stacks its residuals over the rows of `data`; otherwise the term and the index in it.
std::string WhereIs(const LeastSquaresProblem& problem, int index, const MeasurementSet* data,
                    bool* names_row) {
  const LeastSquaresProblem::ResidualOrigin origin = problem.OriginOf(index);
  const size_t rows = data ? data->rows.size() : 0;
  *names_row = false;
  if (rows > 0 && origin.term_residuals % static_cast<int>(rows) == 0) {
    const int per_row = origin.term_residuals / static_cast<int>(rows);
    const Measurement& row = data->rows[static_cast<size_t>(origin.index_in_term / per_row)];
    *names_row = true;
    return fmt::format("{}row '{}'", FormatLocation(data->source, row.line, 0), row.id);
  }
  return fmt::format("residual {} of term {} ({})", origin.index_in_term + 1, origin.term + 1,
                     origin.constraint);
}

// The first residual of the problem's current evaluation that is not finite, larger than
// `absurd`, or whose Jacobian row is not finite or too large to square: -1 if none.
int FirstBadResidualOfJacobian(const LeastSquaresProblem& problem, double absurd,
                               std::string* why) {
  const LeastSquaresProblem::EvaluationRef evaluation = problem.EvaluateInPlace();
  const Eigen::VectorXd& r = evaluation.residuals;
  const Eigen::MatrixXd& J = evaluation.jacobian;
  // |J| beyond 1e150 overflows the normal matrix J^T J.
  constexpr double kLargestSquarable = 1e150;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    if (!std::isfinite(r[i])) {
      *why = fmt::format("its residual is not finite ({})", r[i]);
      return static_cast<int>(i);
    }
    if (std::abs(r[i]) > absurd) {
      *why = fmt::format(
          "its residual {:.3g} is absurd (more than {:.3g}, a thousand times the "
          "machine's size)",
          r[i], absurd);
      return static_cast<int>(i);
    }
    if (J.cols() > 0 &&
        (!J.row(i).allFinite() || J.row(i).cwiseAbs().maxCoeff() > kLargestSquarable)) {
      *why = fmt::format("its Jacobian is not finite or beyond {:.0e}", kLargestSquarable);
      return static_cast<int>(i);
    }
  }
  return -1;
}

// The same from the normal equations, which the solve needs anyway: every residual is finite
// and not absurd, and no Jacobian entry is beyond 1e150 when every diagonal entry of J^T J
// (a sum of squares of one column) is finite and at most 1e300. Only when that test fails is
// the Jacobian itself formed, to find the row.
int FirstBadResidual(const LeastSquaresProblem& problem, double absurd, std::string* why) {
  const LeastSquaresProblem::NormalRef equations = problem.NormalEquationsInPlace();
  const Eigen::VectorXd& r = equations.residuals;
  bool suspect = false;
  for (Eigen::Index i = 0; i < r.size() && !suspect; ++i) {
    suspect = !std::isfinite(r[i]) || std::abs(r[i]) > absurd;
  }
  const Eigen::Index n = equations.normal.cols();
  for (Eigen::Index k = 0; k < n && !suspect; ++k) suspect = !(equations.normal(k, k) <= 1e300);
  if (!suspect) return -1;
  return FirstBadResidualOfJacobian(problem, absurd, why);
}

// The report's per-row residual norms and weights at the problem's current point.
void RecordRows(const LeastSquaresProblem& problem, int rows, SubProblemReport* report) {
  if (rows <= 0) return;
  const Eigen::VectorXd& r = problem.EvaluateInPlace().residuals;
  const Eigen::VectorXd s = problem.RowSquaredNorms(r, rows);
  report->row_residual_norms.assign(s.data(), s.data() + s.size());
  for (double& x : report->row_residual_norms) x = std::sqrt(x);
  const std::vector<int> row_of = problem.ResidualRows(rows);
  report->row_block_size =
      static_cast<int>(std::count_if(row_of.begin(), row_of.end(), [](int k) { return k >= 0; })) /
      rows;
  const Eigen::VectorXd w = problem.RowWeights(r);
  report->row_weights.assign(w.data(), w.data() + w.size());
}

}  // namespace

CalibrationResult RunPlan(const CalibrationPlan& plan, const Optimizer& optimizer,
                          const PlanRunOptions& options) {
  CalibrationResult result;
  result.parameters = CopyStore(plan.initial());
  std::set<std::string> matched;    // the fix and prior patterns that named a block
  std::set<std::string> estimated;  // blocks the stages run so far produced
  CovarianceTracker covariance =
      options.covariance && options.replan
          ? CovarianceTracker(options.data, options.replan, options.pose_form_noise)
          : CovarianceTracker();
  const std::vector<int> order = plan.Order();
  for (const int stage_index : order) {
    const Stage& stage = plan.stages()[stage_index];
    std::vector<SubProblem> parts = stage.build(*result.parameters);
    StageReport report;
    report.name = stage.name;
    std::vector<AppliedChoices> applied(parts.size());
    // The data must determine every sub-problem before anything is solved.
    const auto check = [&](size_t k) {
      SubProblem& part = parts[k];
      if (!part.problem) {
        throw PlanError(fmt::format("stage '{}', {}: no problem built", stage.name, part.label));
      }
      applied[k] = ApplyBlockChoices(options.choices, plan.initial(), *part.problem, &matched);
      if (part.problem->TangentSize() == 0) return;  // all fixed: nothing to determine
      // A value far outside the machine (1e300, x = 1000 m) is a fault of the data, not
      // something a fit can absorb: name its row before any analysis is made of it.
      std::string why;
      const int bad = FirstBadResidual(*part.problem, options.absurd_residual, &why);
      if (bad >= 0) {
        bool names_row = false;
        const std::string where = WhereIs(*part.problem, bad, options.data.get(), &names_row);
        const std::string message = fmt::format(
            "{}{}stage '{}', {}: {}", where, names_row ? ": " : ", ", stage.name, part.label, why);
        if (names_row) throw InputError(message);
        throw Error(message);
      }
      const IdentificationAnalysis start =
          AnalyzeIdentification(*part.problem, AnalysisDetail::kRankOnly);
      if (start.rank_deficient) {
        const std::string count =
            part.problem->NumResiduals() < part.problem->TangentSize()
                ? fmt::format("{} residuals for {} parameters", part.problem->NumResiduals(),
                              part.problem->TangentSize())
                : fmt::format("scaled condition {:.3g}", start.scaled_condition);
        throw DegenerateDataError(fmt::format(
            "stage '{}', {}: the data do not determine {} ({}): more distinct configurations "
            "are needed, with every input varied",
            stage.name, part.label,
            start.null_space.empty() ? "its parameters"
                                     : fmt::format("{}", fmt::join(start.null_space, ", ")),
            count));
      }
    };
    report.parts.resize(parts.size());
    const auto solve = [&](int k) {
      SubProblem& part = parts[k];
      SubProblemReport& part_report = report.parts[k];
      part_report.label = part.label;
      part_report.limb = part.limb;
      const int rows = options.data ? static_cast<int>(options.data->rows.size()) : 0;
      if (options.loss && rows > 0)
        part.problem->SetRowLoss(options.loss(stage.name, part.limb), rows);
      part_report.fixed = applied[k].fixed;
      if (part.problem->TangentSize() == 0) {  // everything fixed: nothing to solve
        part_report.summary.optimizer = optimizer.Name();
        part_report.summary.termination = Termination::kConverged;
        part_report.summary.message = "converged";
        part_report.summary.rms_history = {part.problem->Rms()};
      } else {
        part_report.summary = applied[k].priors.empty()
                                  ? optimizer.Solve(*part.problem, options.solver)
                                  : SolveWithPriors(optimizer, *part.problem, options.solver,
                                                    options.choices, applied[k]);
        part_report.analysis = AnalyzeIdentification(*part.problem);
        part_report.std_dev_by_block = GroupByBlock(*part.problem, part_report.analysis.std_dev);
      }
      if (options.loss) RecordRows(*part.problem, rows, &part_report);
      part_report.priors = PriorOutcomes(*part.problem, applied[k], part_report.std_dev_by_block);
      // The residuals of a sub-problem that rests on inherited blocks are not tested
      // (fit_verdict.h): its record keeps the parameters' part only.
      std::vector<std::string> inherited =
          InheritedBlocks(stage.consumes, estimated, *part.problem, options.choices, part.limb);
      part_report.fit =
          RecordFit(*part.problem, applied[k].data_residuals, rows, inherited.empty());
      part_report.fit.inherited = std::move(inherited);
    };
    for (size_t k = 0; k < parts.size(); ++k) check(k);
    int residuals = 0;
    for (const SubProblem& part : parts) residuals += part.problem->NumResiduals();
    if (options.pool && parts.size() > 1 && optimizer.ThreadSafe() &&
        residuals >= options.parallel_min_residuals) {
      options.pool->ParallelFor(static_cast<int>(parts.size()), solve);
    } else {
      // One at a time: each sub-problem is released once solved and recorded (its terms'
      // per-row data and its evaluation caches), so that the stage holds fewer sub-problems
      // the further it gets. Kept: what the covariance reads, and an unconverged one whose
      // row the check below may name.
      for (size_t k = 0; k < parts.size(); ++k) {
        solve(static_cast<int>(k));
        const bool keep = options.covariance ||
                          (options.stop_unconverged && !report.parts[k].summary.converged());
        if (!keep) parts[k].problem.reset();
      }
    }
    if (options.stop_unconverged) {
      for (size_t k = 0; k < parts.size(); ++k) {
        const SolverSummary& summary = report.parts[k].summary;
        if (summary.converged()) continue;
        std::string why, row;
        const int bad = FirstBadResidual(*parts[k].problem, options.absurd_residual, &why);
        if (bad >= 0) {
          bool names_row = false;
          row = fmt::format("; {}: {}",
                            WhereIs(*parts[k].problem, bad, options.data.get(), &names_row), why);
        }
        throw ConvergenceError(fmt::format(
            "stage '{}', {}: {} did not converge ({} after {} iterations, rms {:.3e}){}",
            stage.name, parts[k].label, summary.optimizer, summary.TerminationText(),
            summary.iterations, summary.final_rms(), row));
      }
    }
    if (options.covariance) covariance.AddStage(stage, *result.parameters, parts);
    for (SubProblem& part : parts) part.write_back(*part.blocks, *result.parameters);
    RestoreFixed(options.choices, plan.initial(), *result.parameters);
    estimated.insert(stage.produces.begin(), stage.produces.end());
    result.stages.push_back(std::move(report));
  }
  CheckChoicesMatched(options.choices, plan.initial().Names(), matched);
  if (options.covariance) result.covariance = covariance.Result();
  return result;
}

}  // namespace pkmcal
