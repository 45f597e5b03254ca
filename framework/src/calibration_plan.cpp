#include "pkmcal/framework/calibration_plan.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/strong_components.hpp>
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

}  // namespace

CalibrationResult RunPlan(const CalibrationPlan& plan, const Optimizer& optimizer,
                          const PlanRunOptions& options) {
  CalibrationResult result;
  result.parameters = CopyStore(plan.initial());
  for (const int stage_index : plan.Order()) {
    const Stage& stage = plan.stages()[stage_index];
    std::vector<SubProblem> parts = stage.build(*result.parameters);
    StageReport report;
    report.name = stage.name;
    // The data must determine every sub-problem before anything is solved.
    for (const SubProblem& part : parts) {
      if (!part.problem) {
        throw PlanError(fmt::format("stage '{}', {}: no problem built", stage.name, part.label));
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
            stage.name, part.label, fmt::join(start.null_space, ", "), count));
      }
    }
    report.parts.resize(parts.size());
    const auto solve = [&](int k) {
      SubProblem& part = parts[k];
      SubProblemReport& part_report = report.parts[k];
      part_report.label = part.label;
      part_report.limb = part.limb;
      part_report.summary = optimizer.Solve(*part.problem, options.solver);
      part_report.analysis = AnalyzeIdentification(*part.problem);
      part_report.std_dev_by_block = GroupByBlock(*part.problem, part_report.analysis.std_dev);
    };
    int residuals = 0;
    for (const SubProblem& part : parts) residuals += part.problem->NumResiduals();
    if (options.pool && parts.size() > 1 && optimizer.ThreadSafe() &&
        residuals >= options.parallel_min_residuals) {
      options.pool->ParallelFor(static_cast<int>(parts.size()), solve);
    } else {
      for (size_t k = 0; k < parts.size(); ++k) solve(static_cast<int>(k));
    }
    for (SubProblem& part : parts) part.write_back(*part.blocks, *result.parameters);
    result.stages.push_back(std::move(report));
  }
  return result;
}

}  // namespace pkmcal
