#include "pkmcal/framework/pose_selection.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "pkmcal/framework/calibration_plan.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/identification_analysis.h"
#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/optimizer.h"
#include "pkmcal/framework/parameter_covariance.h"
#include "pkmcal/framework/simulation.h"

namespace pkmcal {
namespace {

// The ridge of the criterion, in scaled units (mean information per candidate: unit diagonal).
constexpr double kDesignRidge = 1e-9;

// A part with its columns scaled: rows J_i diag(1/d), base likewise.
struct ScaledPart {
  int n = 0;
  double weight = 1.0;
  Eigen::MatrixXd base;
  std::vector<Eigen::MatrixXd> rows;
  Eigen::MatrixXd position, orientation;  // the pose weights in the scaled coordinates
};

std::vector<ScaledPart> Scale(const std::vector<DesignPart>& parts) {
  std::vector<ScaledPart> scaled;
  for (const DesignPart& part : parts) {
    const int n = part.parameters;
    Eigen::VectorXd diagonal = Eigen::VectorXd::Zero(n);
    if (part.base.size()) diagonal += part.base.diagonal();
    for (const Eigen::MatrixXd& J : part.rows) {
      if (J.size()) diagonal += J.colwise().squaredNorm().transpose();
    }
    const double count = std::max<double>(1.0, static_cast<double>(part.rows.size()));
    Eigen::VectorXd inverse(n);
    for (int k = 0; k < n; ++k) {
      const double d = std::sqrt(diagonal[k] / count);
      inverse[k] = d > 0.0 && std::isfinite(d) ? 1.0 / d : 1.0;
    }
    ScaledPart s;
    s.n = n;
    s.weight = part.weight;
    s.base = Eigen::MatrixXd::Zero(n, n);
    if (part.base.size()) s.base = inverse.asDiagonal() * part.base * inverse.asDiagonal();
    // theta = diag(1/d) theta_scaled, so trace(A M^-1) = trace(A_s M_s^-1), A_s = D A D.
    if (part.position_weight.rows() == n) {
      s.position = inverse.asDiagonal() * part.position_weight * inverse.asDiagonal();
    }
    if (part.orientation_weight.rows() == n) {
      s.orientation = inverse.asDiagonal() * part.orientation_weight * inverse.asDiagonal();
    }
    for (const Eigen::MatrixXd& J : part.rows) {
      Eigen::MatrixXd scaled_rows(J.rows(), n);
      if (J.size()) scaled_rows = J * inverse.asDiagonal();
      s.rows.push_back(std::move(scaled_rows));
    }
    scaled.push_back(std::move(s));
  }
  return scaled;
}

// 0..n-1 in a seeded random order (Fisher-Yates from the back): the order in which an
// exchange pass visits the chosen rows.
std::vector<size_t> SeededOrder(size_t n, RandomStream& random) {
  std::vector<size_t> order(n);
  for (size_t k = 0; k < n; ++k) order[k] = k;
  for (size_t k = n; k > 1; --k) {
    const auto r = static_cast<size_t>(random.Uniform() * static_cast<double>(k));
    std::swap(order[k - 1], order[std::min(r, k - 1)]);
  }
  return order;
}

size_t CandidateCount(const std::vector<DesignPart>& parts) {
  size_t count = 0;
  for (const DesignPart& part : parts) count = std::max(count, part.rows.size());
  return count;
}

// log det of a symmetric positive definite matrix; -inf if it is not.
double LogDet(const Eigen::MatrixXd& m) {
  if (m.rows() == 0) return 0.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd& L = llt.matrixLLT();
  double sum = 0.0;
  for (Eigen::Index k = 0; k < L.rows(); ++k) sum += std::log(L(k, k));
  return 2.0 * sum;
}

Eigen::MatrixXd Information(const ScaledPart& part, const std::vector<int>& chosen) {
  Eigen::MatrixXd m = part.base + kDesignRidge * Eigen::MatrixXd::Identity(part.n, part.n);
  for (const int i : chosen) {
    const Eigen::MatrixXd& J = part.rows[static_cast<size_t>(i)];
    if (J.rows()) m.noalias() += J.transpose() * J;
  }
  return m;
}

Eigen::MatrixXd Inverse(const Eigen::MatrixXd& m) {
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) {
    throw Error("pose selection: an information matrix is not positive definite");
  }
  return llt.solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
}

// log det(I + V M^-1 V^T) for the b x n block V: the criterion's gain when V's row is added.
double AddGain(const Eigen::MatrixXd& V, const Eigen::MatrixXd& inverse) {
  if (V.rows() == 0) return 0.0;
  const Eigen::MatrixXd W = V * inverse;
  Eigen::MatrixXd G = W * V.transpose();
  G.diagonal().array() += 1.0;
  return LogDet(G);
}

}  // namespace

int RowsNeeded(const std::vector<DesignPart>& parts, std::string* which) {
  int needed = 0;
  for (const DesignPart& part : parts) {
    if (part.parameters == 0) continue;
    const int b = std::max(1, part.residuals_per_row);
    const int rows = (part.parameters + b - 1) / b;
    if (rows > needed) {
      needed = rows;
      if (which) *which = part.label;
    }
  }
  return needed;
}

double DesignCriterion(const std::vector<DesignPart>& parts, const std::vector<int>& chosen) {
  double sum = 0.0;
  for (const ScaledPart& part : Scale(parts)) {
    if (part.weight != 0.0) sum += part.weight * LogDet(Information(part, chosen));
  }
  return sum;
}

namespace {

std::vector<int> Search(const std::vector<DesignPart>& parts, int count, RandomStream& random,
                        const SelectionOptions& options) {
  const int candidates = static_cast<int>(CandidateCount(parts));
  if (count < 0 || count > candidates) {
    throw Error(fmt::format("pose selection: {} rows asked of {} candidates", count, candidates));
  }
  const std::vector<ScaledPart> scaled = Scale(parts);
  const size_t P = scaled.size();
  std::vector<Eigen::MatrixXd> information(P), inverse(P);
  for (size_t l = 0; l < P; ++l) {
    information[l] = Information(scaled[l], {});
    inverse[l] = Inverse(information[l]);
  }
  std::vector<char> taken(static_cast<size_t>(candidates), 0);
  std::vector<int> chosen;
  const auto block = [&](size_t l, int i) -> const Eigen::MatrixXd& {
    return scaled[l].rows[static_cast<size_t>(i)];
  };
  const auto refresh = [&](size_t l) { inverse[l] = Inverse(information[l]); };
  // Greedy: add the candidate that raises the criterion most.
  for (int step = 0; step < count; ++step) {
    if (options.progress) options.progress("greedy", step, count);
    int best = -1;
    double best_gain = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < candidates; ++j) {
      if (taken[static_cast<size_t>(j)]) continue;
      double gain = 0.0;
      for (size_t l = 0; l < P; ++l) {
        if (scaled[l].weight != 0.0) gain += scaled[l].weight * AddGain(block(l, j), inverse[l]);
      }
      if (gain > best_gain) {
        best_gain = gain;
        best = j;
      }
    }
    taken[static_cast<size_t>(best)] = 1;
    chosen.push_back(best);
    for (size_t l = 0; l < P; ++l) {
      const Eigen::MatrixXd& V = block(l, best);
      if (V.rows()) {
        information[l].noalias() += V.transpose() * V;
        refresh(l);
      }
    }
  }
  // Exchange: for each chosen row, in a seeded order, the swap that raises the criterion
  // most, while one does.
  for (int pass = 0; pass < options.max_passes && count > 0 && count < candidates; ++pass) {
    if (options.progress) options.progress("exchange", pass, options.max_passes);
    const std::vector<size_t> order = SeededOrder(chosen.size(), random);
    bool improved = false;
    for (const size_t position : order) {
      const int i = chosen[position];
      // Each part without row i: log det change and the inverse, by Woodbury.
      double removal = 0.0;
      std::vector<Eigen::MatrixXd> without(P);
      bool ok = true;
      for (size_t l = 0; l < P && ok; ++l) {
        const Eigen::MatrixXd& U = block(l, i);
        if (U.rows() == 0 || scaled[l].weight == 0.0) {
          without[l] = inverse[l];
          continue;
        }
        const Eigen::MatrixXd W = U * inverse[l];  // b x n
        Eigen::MatrixXd K = -W * U.transpose();
        K.diagonal().array() += 1.0;
        const Eigen::LLT<Eigen::MatrixXd> llt(K);
        if (llt.info() != Eigen::Success) {
          ok = false;
          break;
        }
        removal += scaled[l].weight * LogDet(K);
        without[l] = inverse[l] + W.transpose() * llt.solve(W);
      }
      if (!ok) continue;
      int best = -1;
      double best_gain = 1e-9;  // an exchange must raise the criterion by more than round-off
      for (int j = 0; j < candidates; ++j) {
        if (taken[static_cast<size_t>(j)]) continue;
        double gain = removal;
        for (size_t l = 0; l < P; ++l) {
          if (scaled[l].weight != 0.0) gain += scaled[l].weight * AddGain(block(l, j), without[l]);
        }
        if (gain > best_gain) {
          best_gain = gain;
          best = j;
        }
      }
      if (best < 0) continue;
      // The rank updates can lose accuracy near a singular part: the swap is taken only if
      // the criterion, recomputed from the updated matrices, rises.
      std::vector<Eigen::MatrixXd> updated = information;
      double before = 0.0, after = 0.0;
      for (size_t l = 0; l < P; ++l) {
        const Eigen::MatrixXd& U = block(l, i);
        const Eigen::MatrixXd& V = block(l, best);
        if (U.rows()) updated[l].noalias() -= U.transpose() * U;
        if (V.rows()) updated[l].noalias() += V.transpose() * V;
        if (scaled[l].weight == 0.0) continue;
        before += scaled[l].weight * LogDet(information[l]);
        after += scaled[l].weight * LogDet(updated[l]);
      }
      if (!(after > before + 1e-9)) continue;
      improved = true;
      taken[static_cast<size_t>(i)] = 0;
      taken[static_cast<size_t>(best)] = 1;
      chosen[position] = best;
      for (size_t l = 0; l < P; ++l) {
        if (block(l, i).rows() == 0 && block(l, best).rows() == 0) continue;
        information[l] = std::move(updated[l]);
        refresh(l);
      }
    }
    if (!improved) break;
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace

std::vector<int> SelectDOptimal(const std::vector<DesignPart>& parts, int count,
                                RandomStream& random, const SelectionOptions& options) {
  std::vector<int> chosen = Search(parts, count, random, options);
  bool weightless = false;
  for (const DesignPart& part : parts) weightless |= part.weight == 0.0;
  if (weightless && !DesignDetermines(parts, chosen)) {
    std::vector<DesignPart> all = parts;
    for (DesignPart& part : all) part.weight = 1.0;
    chosen = Search(all, count, random, options);
  }
  return chosen;
}

namespace {

// A part's I-weight in scaled coordinates, P + L^2 O; empty without pose weights.
Eigen::MatrixXd PoseWeight(const ScaledPart& part, double orientation_length) {
  if (part.position.rows() != part.n || part.n == 0) return {};
  Eigen::MatrixXd a = part.position;
  if (orientation_length != 0.0 && part.orientation.rows() == part.n) {
    a += orientation_length * orientation_length * part.orientation;
  }
  return a;
}

}  // namespace

double PoseCriterion(const std::vector<DesignPart>& parts, const std::vector<int>& chosen,
                     double orientation_length) {
  double sum = 0.0;
  for (const ScaledPart& part : Scale(parts)) {
    const Eigen::MatrixXd a = PoseWeight(part, orientation_length);
    if (a.size() == 0) continue;
    const Eigen::LLT<Eigen::MatrixXd> llt(Information(part, chosen));
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    sum += llt.solve(a).trace();
  }
  return sum;
}

std::vector<int> SelectPoseOptimal(const std::vector<DesignPart>& parts, int count,
                                   RandomStream& random, const SelectionOptions& options) {
  std::vector<int> chosen = SelectDOptimal(parts, count, random, options);
  const std::vector<ScaledPart> scaled = Scale(parts);
  std::vector<size_t> weighed;  // the parts with pose weights
  std::vector<Eigen::MatrixXd> weight(scaled.size());
  for (size_t l = 0; l < scaled.size(); ++l) {
    weight[l] = PoseWeight(scaled[l], options.orientation_length);
    if (weight[l].size()) weighed.push_back(l);
  }
  const int candidates = static_cast<int>(CandidateCount(parts));
  if (weighed.empty() || count <= 0 || count >= candidates) return chosen;
  std::vector<Eigen::MatrixXd> information(scaled.size()), inverse(scaled.size());
  const auto value = [&]() {
    double sum = 0.0;
    for (const size_t l : weighed) sum += (weight[l] * inverse[l]).trace();
    return sum;
  };
  for (const size_t l : weighed) {
    information[l] = Information(scaled[l], chosen);
    inverse[l] = Inverse(information[l]);
  }
  double current = value();
  std::vector<char> taken(static_cast<size_t>(candidates), 0);
  for (const int i : chosen) taken[static_cast<size_t>(i)] = 1;
  const auto block = [&](size_t l, int i) -> const Eigen::MatrixXd& {
    return scaled[l].rows[static_cast<size_t>(i)];
  };
  for (int pass = 0; pass < options.max_passes; ++pass) {
    if (options.progress) options.progress("pose exchange", pass, options.max_passes);
    const std::vector<size_t> order = SeededOrder(chosen.size(), random);
    bool improved = false;
    for (const size_t position : order) {
      const int i = chosen[position];
      // Without row i (Woodbury): M_-^-1 = M^-1 + W^T (I - W U^T)^-1 W, W = U M^-1.
      std::vector<Eigen::MatrixXd> without(scaled.size());
      bool ok = true;
      double removed = 0.0;
      for (const size_t l : weighed) {
        const Eigen::MatrixXd& U = block(l, i);
        if (U.rows() == 0) {
          without[l] = inverse[l];
        } else {
          const Eigen::MatrixXd W = U * inverse[l];
          Eigen::MatrixXd K = -W * U.transpose();
          K.diagonal().array() += 1.0;
          const Eigen::LLT<Eigen::MatrixXd> llt(K);
          if (llt.info() != Eigen::Success) {
            ok = false;
            break;
          }
          without[l] = inverse[l] + W.transpose() * llt.solve(W);
        }
        removed += (weight[l] * without[l]).trace();
      }
      if (!ok) continue;
      // Adding V to M_-: the trace falls by trace((I + V M_-^-1 V^T)^-1 V M_-^-1 A M_-^-1 V^T).
      int best = -1;
      double best_value = current * (1.0 - 1e-9);
      for (int j = 0; j < candidates; ++j) {
        if (taken[static_cast<size_t>(j)]) continue;
        double v = removed;
        for (const size_t l : weighed) {
          const Eigen::MatrixXd& V = block(l, j);
          if (V.rows() == 0) continue;
          const Eigen::MatrixXd W = V * without[l];
          Eigen::MatrixXd G = W * V.transpose();
          G.diagonal().array() += 1.0;
          const Eigen::MatrixXd H = W * weight[l] * W.transpose();
          const Eigen::LLT<Eigen::MatrixXd> llt(G);
          v -= llt.solve(H).trace();
        }
        if (v < best_value) {
          best_value = v;
          best = j;
        }
      }
      if (best < 0) continue;
      // Taken only if, recomputed from the updated matrices, the criterion falls and every
      // part (the weightless ones too) stays determined.
      std::vector<int> trial = chosen;
      trial[position] = best;
      if (!DesignDetermines(parts, trial)) continue;
      std::vector<Eigen::MatrixXd> updated = information, updated_inverse = inverse;
      double after = 0.0;
      for (const size_t l : weighed) {
        updated[l] = Information(scaled[l], trial);
        updated_inverse[l] = Inverse(updated[l]);
        after += (weight[l] * updated_inverse[l]).trace();
      }
      if (!(after < current * (1.0 - 1e-9))) continue;
      improved = true;
      taken[static_cast<size_t>(i)] = 0;
      taken[static_cast<size_t>(best)] = 1;
      chosen = std::move(trial);
      information = std::move(updated);
      inverse = std::move(updated_inverse);
      current = after;
    }
    if (!improved) break;
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

bool DesignDetermines(const std::vector<DesignPart>& parts, const std::vector<int>& chosen,
                      std::string* which) {
  const std::vector<ScaledPart> scaled = Scale(parts);
  for (size_t l = 0; l < scaled.size(); ++l) {
    if (scaled[l].n == 0) continue;
    Eigen::MatrixXd m = scaled[l].base;
    for (const int i : chosen) {
      const Eigen::MatrixXd& J = scaled[l].rows[static_cast<size_t>(i)];
      if (J.rows()) m.noalias() += J.transpose() * J;
    }
    const Eigen::VectorXd d = m.diagonal().cwiseMax(0.0).cwiseSqrt();
    bool regular = (d.array() > 0.0).all();
    if (regular) {
      const Eigen::VectorXd inv = d.cwiseInverse();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(inv.asDiagonal() * m *
                                                                 inv.asDiagonal());
      const Eigen::VectorXd& lambda = eigen.eigenvalues();
      regular = lambda[0] > 0.0 &&
                std::sqrt(lambda[lambda.size() - 1] / lambda[0]) < kRankDeficientScaledCondition;
    }
    if (!regular) {
      if (which) *which = parts[l].label;
      return false;
    }
  }
  return true;
}

CandidateScreen ScreenCandidates(const Mechanism& mechanism,
                                 const std::vector<Eigen::VectorXd>& candidates) {
  CandidateScreen screen;
  std::vector<int> reachable;
  std::vector<double> condition;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(mechanism, candidates[i]);
    if (!fk.converged()) {
      ++screen.unreachable;
      continue;
    }
    Vector6d c;
    Matrix6d J;
    ClosureJacobians jacobians;
    jacobians.J_c_pose = &J;
    mechanism.EvaluateClosure(candidates[i], fk.pose, &c, jacobians);
    const Eigen::JacobiSVD<Matrix6d> svd(J);
    const Vector6d& s = svd.singularValues();
    const double cond =
        s[5] > 0.0 && J.allFinite() ? s[0] / s[5] : std::numeric_limits<double>::infinity();
    reachable.push_back(static_cast<int>(i));
    condition.push_back(cond);
  }
  std::vector<double> sorted = condition;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  for (size_t k = 0; k < reachable.size(); ++k) {
    if (condition[k] > 100.0 * median || !(condition[k] < 1e8)) {
      ++screen.near_singular;
    } else {
      screen.usable.push_back(reachable[k]);
    }
  }
  return screen;
}

namespace {

using StageVisitor =
    std::function<void(int order, const Stage& stage, bool final, const ParameterStore& before,
                       std::vector<SubProblem>& parts)>;

// Runs the plan on `data` stage by stage (Gauss-Newton from the machine's geometry), calling
// `visit` after each stage's solve, before its write-back; `final`: the stage writes a block
// no later stage writes. Returns the final parameters.
std::unique_ptr<ParameterStore> RunStages(const Mechanism& mechanism,
                                          const std::shared_ptr<const MeasurementSet>& data,
                                          const CalibrationOptions& options,
                                          const StageVisitor& visit) {
  const std::unique_ptr<CalibrationPlan> plan = mechanism.MakeCalibrationPlan(data, options);
  if (!plan) throw Error(fmt::format("the {} mechanism has no calibration plan", mechanism.name()));
  std::unique_ptr<ParameterStore> parameters = CopyStore(plan->initial());
  GaussNewtonOptimizer optimizer;
  const std::vector<int> stages = plan->Order();
  for (size_t order = 0; order < stages.size(); ++order) {
    const Stage& stage = plan->stages()[static_cast<size_t>(stages[order])];
    bool is_final = false;
    for (const std::string& block : stage.produces) {
      bool later = false;
      for (size_t s = order + 1; s < stages.size() && !later; ++s) {
        const std::vector<std::string>& p = plan->stages()[static_cast<size_t>(stages[s])].produces;
        later = std::find(p.begin(), p.end(), block) != p.end();
      }
      is_final |= !later;
    }
    std::vector<SubProblem> parts = stage.build(*parameters);
    for (SubProblem& part : parts) {
      if (!part.problem) {
        throw Error(fmt::format("stage '{}', {}: no problem built", stage.name, part.label));
      }
      if (part.problem->TangentSize() > 0) optimizer.Solve(*part.problem, SolverOptions{});
    }
    visit(static_cast<int>(order), stage, is_final, *parameters, parts);
    for (SubProblem& part : parts) part.write_back(*part.blocks, *parameters);
  }
  return parameters;
}

// Finite-difference step (m or rad) of the pose sensitivities.
constexpr double kPoseStep = 1e-6;

// The pose weights of `part` (solved, not yet written back into `before`) at `at`, where the
// machine's poses are `poses` (nothing: skipped): mean over the inputs of D^T D for the
// position and the orientation rows of D = dT/dtheta, theta the part's tangent coordinates
// (each moved by +-kPoseStep, written back into a copy of the plan's parameters). An input
// where a moved machine's forward kinematics fails is left out.
void PoseWeights(const Mechanism& mechanism, const ParameterStore& before, SubProblem& part,
                 const std::vector<Eigen::VectorXd>& at,
                 const std::vector<std::optional<Pose>>& poses, DesignPart& design) {
  LeastSquaresProblem& problem = *part.problem;
  const int n = problem.TangentSize();
  std::vector<Eigen::MatrixXd> D(at.size(), Eigen::MatrixXd::Zero(6, n));
  std::vector<char> ok(at.size(), 0);
  for (size_t x = 0; x < at.size(); ++x) ok[x] = poses[x].has_value();
  const std::vector<Eigen::VectorXd> state = problem.SaveState();
  for (int k = 0; k < n; ++k) {
    std::unique_ptr<Mechanism> moved[2];
    for (int side = 0; side < 2; ++side) {
      problem.RestoreState(state);
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(n);
      delta[k] = side == 0 ? kPoseStep : -kPoseStep;
      problem.Plus(delta);
      std::unique_ptr<ParameterStore> store = CopyStore(before);
      part.write_back(*part.blocks, *store);
      moved[side] = mechanism.WithParameters(*store);
    }
    for (size_t x = 0; x < at.size(); ++x) {
      if (!ok[x]) continue;
      const ForwardKinematicsResult plus = SolveForwardKinematicsFrom(*moved[0], at[x], *poses[x]);
      const ForwardKinematicsResult minus = SolveForwardKinematicsFrom(*moved[1], at[x], *poses[x]);
      if (!plus.converged() || !minus.converged()) {
        ok[x] = 0;
        continue;
      }
      D[x].col(k) = PoseDifference(minus.pose, plus.pose) / (2 * kPoseStep);
    }
  }
  problem.RestoreState(state);
  design.position_weight = Eigen::MatrixXd::Zero(n, n);
  design.orientation_weight = Eigen::MatrixXd::Zero(n, n);
  int used = 0;
  for (size_t x = 0; x < at.size(); ++x) {
    if (!ok[x]) continue;
    design.position_weight.noalias() += D[x].topRows(3).transpose() * D[x].topRows(3);
    design.orientation_weight.noalias() += D[x].bottomRows(3).transpose() * D[x].bottomRows(3);
    ++used;
  }
  if (used == 0) {
    design.position_weight.resize(0, 0);
    design.orientation_weight.resize(0, 0);
    return;
  }
  design.position_weight /= used;
  design.orientation_weight /= used;
}

std::shared_ptr<MeasurementSet> Measure(const Mechanism& mechanism,
                                        const std::vector<Eigen::VectorXd>& inputs, double sigma,
                                        std::uint64_t seed, std::vector<int>* configuration) {
  RandomStream random(seed);
  const ReflectorLayout layout =
      CoincidentReflectorLayout(mechanism.PlatformRadius(), mechanism.BaseRadius());
  SimulationResult result = SimulateMeasurements(mechanism, inputs, layout, sigma, random);
  if (configuration) *configuration = result.configuration;
  return std::make_shared<MeasurementSet>(std::move(result.data));
}

}  // namespace

std::vector<DesignPart> PlanDesign(const Mechanism& mechanism,
                                   const std::vector<Eigen::VectorXd>& candidates,
                                   const CalibrationOptions& options,
                                   const std::vector<Eigen::VectorXd>& validation) {
  std::vector<std::optional<Pose>> poses;
  for (const Eigen::VectorXd& x : validation) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(mechanism, x);
    poses.push_back(fk.converged() ? std::optional<Pose>(fk.pose) : std::nullopt);
  }
  std::vector<int> configuration;
  const std::shared_ptr<MeasurementSet> data =
      Measure(mechanism, candidates, 0.0, 1, &configuration);
  const int rows = static_cast<int>(data->rows.size());
  if (rows == 0) throw Error("pose selection: no candidate is reachable");
  std::vector<DesignPart> design;
  RunStages(mechanism, data, options,
            [&](int, const Stage& stage, bool final, const ParameterStore& before,
                std::vector<SubProblem>& parts) {
              for (SubProblem& part : parts) {
                const LeastSquaresProblem& problem = *part.problem;
                DesignPart d;
                d.label = fmt::format("stage '{}', {}", stage.name, part.label);
                d.parameters = problem.TangentSize();
                if (d.parameters == 0) continue;
                Eigen::VectorXd r;
                Eigen::MatrixXd J;
                problem.Evaluate(&r, &J);
                const std::vector<int> row_of = problem.ResidualRows(rows);
                std::vector<std::vector<int>> members(static_cast<size_t>(rows));
                std::vector<int> other;
                for (size_t k = 0; k < row_of.size(); ++k) {
                  (row_of[k] >= 0 ? members[static_cast<size_t>(row_of[k])] : other)
                      .push_back(static_cast<int>(k));
                }
                d.residuals_per_row = static_cast<int>(members[0].size());
                if (d.residuals_per_row == 0) {
                  throw Error(fmt::format(
                      "{}: its residuals are not stacked row by row, so the rows' share of "
                      "its information is unknown",
                      d.label));
                }
                d.base = Eigen::MatrixXd::Zero(d.parameters, d.parameters);
                for (const int k : other) d.base.noalias() += J.row(k).transpose() * J.row(k);
                d.rows.assign(candidates.size(), Eigen::MatrixXd(0, d.parameters));
                for (int row = 0; row < rows; ++row) {
                  const std::vector<int>& m = members[static_cast<size_t>(row)];
                  Eigen::MatrixXd block(static_cast<Eigen::Index>(m.size()), d.parameters);
                  for (size_t k = 0; k < m.size(); ++k)
                    block.row(static_cast<Eigen::Index>(k)) = J.row(m[k]);
                  d.rows[static_cast<size_t>(configuration[static_cast<size_t>(row)])] =
                      std::move(block);
                }
                // Weight 1 for the parts of stages that write a block no later stage writes.
                d.weight = final ? 1.0 : 0.0;
                if (final && !validation.empty()) {
                  PoseWeights(mechanism, before, part, validation, poses, d);
                }
                design.push_back(std::move(d));
              }
            });
  return design;
}

std::vector<std::vector<double>> PlanNoise(const Mechanism& mechanism,
                                           const std::vector<Eigen::VectorXd>& candidates,
                                           const CalibrationOptions& options, double sigma,
                                           std::uint64_t seed) {
  const std::shared_ptr<MeasurementSet> data = Measure(mechanism, candidates, sigma, seed, nullptr);
  std::vector<std::vector<double>> noise;
  RunStages(mechanism, data, options,
            [&](int, const Stage&, bool, const ParameterStore&, std::vector<SubProblem>& parts) {
              std::vector<double> stage_noise;
              for (const SubProblem& part : parts) {
                const int n = part.problem->TangentSize();
                const int m = part.problem->NumResiduals();
                Eigen::VectorXd r;
                part.problem->Evaluate(&r, nullptr);
                stage_noise.push_back(n > 0 && m > n ? r.squaredNorm() / (m - n) : -1.0);
              }
              noise.push_back(std::move(stage_noise));
            });
  return noise;
}

std::vector<PoseSigma> PredictDesign(const Mechanism& mechanism,
                                     const std::vector<Eigen::VectorXd>& chosen,
                                     const CalibrationOptions& options,
                                     const std::vector<std::vector<double>>& noise,
                                     const std::vector<Eigen::VectorXd>& at) {
  const std::shared_ptr<MeasurementSet> data = Measure(mechanism, chosen, 0.0, 1, nullptr);
  CovarianceTracker tracker;
  const std::unique_ptr<ParameterStore> parameters = RunStages(
      mechanism, data, options,
      [&](int order, const Stage& stage, bool, const ParameterStore& before,
          std::vector<SubProblem>& parts) {
        const std::vector<double> none;
        tracker.AddStage(
            stage, before, parts,
            static_cast<size_t>(order) < noise.size() ? noise[static_cast<size_t>(order)] : none);
      });
  const std::unique_ptr<Mechanism> calibrated = mechanism.WithParameters(*parameters);
  return PredictPoseSigmas(*calibrated, *parameters, tracker.Result(), at);
}

std::vector<int> RegularDesign(const std::vector<Eigen::VectorXd>& candidates,
                               const std::vector<int>& usable, int count, RandomStream& random) {
  if (usable.empty() || count <= 0) return {};
  if (count > static_cast<int>(usable.size())) {
    throw Error(
        fmt::format("pose selection: {} rows asked of {} candidates", count, usable.size()));
  }
  const Eigen::Index k = candidates[static_cast<size_t>(usable[0])].size();
  Eigen::VectorXd low = candidates[static_cast<size_t>(usable[0])], high = low;
  for (const int i : usable) {
    low = low.cwiseMin(candidates[static_cast<size_t>(i)]);
    high = high.cwiseMax(candidates[static_cast<size_t>(i)]);
  }
  const Eigen::VectorXd span = (high - low).unaryExpr([](double s) { return s > 0.0 ? s : 1.0; });
  // The largest n with n^k <= count.
  int levels = 1;
  const auto power = [&](int n) {
    double p = 1.0;
    for (Eigen::Index d = 0; d < k; ++d) p *= n;
    return p;
  };
  while (power(levels + 1) <= count) ++levels;
  std::vector<char> taken(candidates.size(), 0);
  std::vector<int> design;
  const int points = static_cast<int>(power(levels));
  for (int p = 0; p < points && design.size() < usable.size(); ++p) {
    // Grid point p, the last input fastest (as InputGrid).
    Eigen::VectorXd g(k);
    int rest = p;
    for (Eigen::Index d = k - 1; d >= 0; --d) {
      const int level = rest % levels;
      rest /= levels;
      g[d] = levels == 1 ? 0.5 * (low[d] + high[d])
                         : low[d] + (high[d] - low[d]) * level / (levels - 1);
    }
    int best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (const int i : usable) {
      if (taken[static_cast<size_t>(i)]) continue;
      const double distance =
          (candidates[static_cast<size_t>(i)] - g).cwiseQuotient(span).squaredNorm();
      if (distance < best_distance) {
        best_distance = distance;
        best = i;
      }
    }
    taken[static_cast<size_t>(best)] = 1;
    design.push_back(best);
  }
  std::vector<int> rest;
  for (const int i : usable) {
    if (!taken[static_cast<size_t>(i)]) rest.push_back(i);
  }
  while (static_cast<int>(design.size()) < count) {
    const auto r = static_cast<size_t>(random.Uniform() * static_cast<double>(rest.size()));
    const size_t pick = std::min(r, rest.size() - 1);
    design.push_back(rest[pick]);
    rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(pick));
  }
  std::sort(design.begin(), design.end());
  return design;
}

}  // namespace pkmcal
