#include "pkmcal/framework/simulation.h"

#include <fmt/format.h>

#include <cmath>

#include "pkmcal/framework/actuator_gains.h"
#include "pkmcal/framework/forward_kinematics.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {
namespace {

ReflectorTriangle Transformed(const Pose& pose, const ReflectorTriangle& t) {
  return {pose.Apply(t.first), pose.Apply(t.second), pose.Apply(t.third)};
}

Pose FrameOf(const ReflectorTriangle& t) {
  std::string why;
  const std::optional<Pose> frame = FrameFromReflectors(t, &why);
  return frame ? *frame : Pose{};  // layouts are built non-degenerate
}

// The tracker stands about 2 m from the machine, turned and slightly tilted.
Pose DefaultTrackerPose() {
  Pose base_in_tracker;
  base_in_tracker.rotation = RotationFromEulerUVW(0.02, -0.015, 2.1);
  base_in_tracker.position = {0.6, 1.9, 0.1};
  return base_in_tracker;
}

}  // namespace

ReflectorTriangle CanonicalTriangle(double radius) {
  ReflectorTriangle t;
  const auto corner = [radius](int k) {
    const double angle = 2.0 * k * M_PI / 3.0;
    return Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), 0.0);
  };
  t.first = corner(0);
  t.second = corner(1);
  t.third = corner(2);
  return t;
}

ReflectorLayout CoincidentReflectorLayout(double platform_radius, double base_radius) {
  return {CanonicalTriangle(platform_radius), CanonicalTriangle(base_radius), DefaultTrackerPose()};
}

ReflectorLayout OffsetReflectorLayout(double platform_radius, double base_radius, double height,
                                      RandomStream& random) {
  auto jitter = [&random](double size) {
    return Eigen::Vector3d(random.Uniform(-size, size), random.Uniform(-size, size),
                           random.Uniform(-size, size));
  };
  // Platform reflectors: `height` above the joints, a few mm off-centre, ~10 mrad about w.
  Pose platform_offset;
  platform_offset.position = {random.Uniform(-3e-3, 3e-3), random.Uniform(-3e-3, 3e-3), height};
  platform_offset.rotation =
      ExpRotation({random.Uniform(-2e-3, 2e-3), random.Uniform(-2e-3, 2e-3),
                   (random.Uniform() < 0.5 ? -1.0 : 1.0) * random.Uniform(8e-3, 12e-3)});
  ReflectorTriangle platform =
      Transformed(platform_offset, CanonicalTriangle(0.9 * platform_radius));
  platform.first += jitter(1e-3);
  platform.second += jitter(1e-3);
  platform.third += jitter(1e-3);
  // Base reflectors: a few mm and mrad off the base frame, on a wider circle.
  Pose base_offset;
  base_offset.position = jitter(3e-3);
  base_offset.rotation = ExpRotation(jitter(3e-3));
  ReflectorTriangle base = Transformed(base_offset, CanonicalTriangle(1.2 * base_radius));
  return {platform, base, DefaultTrackerPose()};
}

Pose PlatformReflectorFrame(const ReflectorLayout& layout) {
  return FrameOf(layout.platform_in_tool);
}
Pose BaseReflectorFrame(const ReflectorLayout& layout) { return FrameOf(layout.base_in_base); }

std::vector<Eigen::VectorXd> InputGrid(int num_actuators, int levels, double range) {
  std::vector<Eigen::VectorXd> grid;
  if (num_actuators <= 0 || levels <= 0) return grid;
  std::vector<int> index(num_actuators, 0);
  const auto level_value = [&](int i) {
    return levels == 1 ? 0.0 : -range + 2.0 * range * i / (levels - 1);
  };
  while (true) {
    Eigen::VectorXd q(num_actuators);
    for (int a = 0; a < num_actuators; ++a) q[a] = level_value(index[a]);
    grid.push_back(q);
    int a = num_actuators - 1;  // the last actuator varies fastest (Eq. 24)
    while (a >= 0 && ++index[a] == levels) index[a--] = 0;
    if (a < 0) break;
  }
  return grid;
}

bool IsEvenGridCell(int index, int num_actuators, int levels) {
  int sum = 0;
  for (int a = 0; a < num_actuators; ++a, index /= levels) sum += index % levels;
  return sum % 2 == 0;
}

SimulationResult SimulateMeasurements(const Mechanism& machine,
                                      const std::vector<Eigen::VectorXd>& inputs,
                                      const ReflectorLayout& layout, double noise_sigma,
                                      RandomStream& random) {
  SimulationResult result;
  result.data.form = MeasurementForm::kPose;
  const int width = std::max(3, static_cast<int>(std::to_string(inputs.size()).size()));
  const ReflectorTriangle base_points = Transformed(layout.base_in_tracker, layout.base_in_base);
  for (size_t k = 0; k < inputs.size(); ++k) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, inputs[k]);
    if (!fk.converged()) {
      ++result.skipped;
      continue;
    }
    const Pose tool_in_tracker = layout.base_in_tracker * fk.pose;
    ReflectorPoints points{Transformed(tool_in_tracker, layout.platform_in_tool), base_points};
    for (Eigen::Vector3d* p :
         {&points.platform.first, &points.platform.second, &points.platform.third,
          &points.base.first, &points.base.second, &points.base.third}) {
      for (int c = 0; c < 3; ++c) (*p)[c] += random.Gaussian(noise_sigma);
    }
    std::string why;
    const std::optional<Pose> tool = FrameFromReflectors(points.platform, &why);
    const std::optional<Pose> base = FrameFromReflectors(points.base, &why);
    if (!tool || !base) {
      ++result.skipped;
      continue;
    }
    Measurement m;
    m.id = fmt::format("n{:0{}d}", k + 1, width);
    m.inputs = inputs[k];
    m.pose = RelativePose(*base, *tool);
    m.points = points;
    result.data.rows.push_back(std::move(m));
    result.configuration.push_back(static_cast<int>(k));
  }
  return result;
}

SimulatedExperiment SimulateExperiment(const Mechanism& model, const ExperimentOptions& options) {
  RandomStream random(options.seed);
  SimulatedExperiment experiment;
  std::unique_ptr<Mechanism> perturbed;
  if (options.perturb > 0.0) {
    perturbed = model.Perturbed(options.perturb, random);
    experiment.layout = OffsetReflectorLayout(perturbed->PlatformRadius(), perturbed->BaseRadius(),
                                              options.reflector_height, random);
  } else {
    experiment.layout = CoincidentReflectorLayout(model.PlatformRadius(), model.BaseRadius());
  }
  if (options.perturb_gains > 0.0) {
    RandomStream gain_random(options.seed ^ 0x9e3779b97f4a7c15ULL);
    perturbed =
        PerturbActuatorGains(perturbed ? *perturbed : model, options.perturb_gains, gain_random);
  }
  const Mechanism& machine = perturbed ? *perturbed : model;
  const int actuators = model.num_actuators();
  const bool grid = options.inputs.empty();
  experiment.all = SimulateMeasurements(
      machine, grid ? InputGrid(actuators, options.levels, options.range) : options.inputs,
      experiment.layout, options.noise_sigma, random);
  experiment.skipped = experiment.all.skipped;
  experiment.truth = machine.ReExpressed(BaseReflectorFrame(experiment.layout),
                                         PlatformReflectorFrame(experiment.layout));
  experiment.identify.source = experiment.validate.source = "simulation";
  for (size_t row = 0; row < experiment.all.data.rows.size(); ++row) {
    const bool even =
        !grid || IsEvenGridCell(experiment.all.configuration[row], actuators, options.levels);
    (even ? experiment.identify : experiment.validate)
        .rows.push_back(experiment.all.data.rows[row]);
  }
  return experiment;
}

MeasurementSet NoiseFreePoses(const Mechanism& machine, const MeasurementSet& rows) {
  MeasurementSet exact;
  exact.source = rows.source;
  exact.form = MeasurementForm::kPose;
  for (const Measurement& m : rows.rows) {
    const ForwardKinematicsResult fk = SolveForwardKinematics(machine, m.inputs);
    if (!fk.converged()) continue;
    Measurement copy = m;
    copy.pose = fk.pose;
    copy.points.reset();
    exact.rows.push_back(std::move(copy));
  }
  return exact;
}

}  // namespace pkmcal
