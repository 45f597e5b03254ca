#pragma once
// Simulated measurements of a machine with a laser tracker, as in the seed's Section 4:
// three reflectors on the platform, three on the base, Gaussian noise on every reflector
// coordinate, frames from the reflectors by Eqs. (22)-(23).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/mechanism.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"
#include "pkmcal/framework/reflector_frame.h"

namespace pkmcal {

/// Where the reflectors are: platform ones in the machine's {T}, base ones in its {S}, and
/// the machine's {S} in the tracker frame.
struct ReflectorLayout {
  ReflectorTriangle platform_in_tool;
  ReflectorTriangle base_in_base;
  Pose base_in_tracker;
};

/// An equilateral triangle of circumradius `radius` in the xy plane of its frame, first point
/// on the x axis, counter-clockwise: its Eq. (23) frame is that frame itself.
ReflectorTriangle CanonicalTriangle(double radius);

/// The layout whose reflector frames are the machine's own {T} and {S}: validating the
/// machine on noise-free data then gives zero error. Tracker about 2 m away.
ReflectorLayout CoincidentReflectorLayout(double platform_radius, double base_radius);

/// A layout as on a real machine (the seed's Section 4): platform reflectors `height` above
/// the tool frame's plane, a few mm off-centre and turned ~10 mrad about w; base reflectors
/// a few mm and mrad off the base frame. Drawn from `random`.
ReflectorLayout OffsetReflectorLayout(double platform_radius, double base_radius, double height,
                                      RandomStream& random);

/// The Eq. (23) frames of a layout's triangles, in {T} and {S}: the data's frames.
Pose PlatformReflectorFrame(const ReflectorLayout& layout);
Pose BaseReflectorFrame(const ReflectorLayout& layout);

/// All N^k grid points of k actuators with `levels` values each, evenly over [-range, range],
/// in the seed's Eq. (24) order (the last actuator fastest). levels = 1 gives the centre.
std::vector<Eigen::VectorXd> InputGrid(int num_actuators, int levels, double range);

/// The checkerboard split of a grid (docs/seed-paper.md): whether configuration `index` (0-based,
/// in InputGrid's order) has an even sum of level indices. Even cells identify, odd ones validate;
/// every input level stays in both halves.
bool IsEvenGridCell(int index, int num_actuators, int levels);

struct SimulationResult {
  MeasurementSet data;  ///< rows with pose and reflector points (either form can be written)
  int skipped = 0;      ///< configurations where forward kinematics failed (unreachable)
  std::vector<int> configuration;  ///< each row's 0-based index in the input list
};

/// Measures `machine` (geometry in its joint frames {S}, {T}) at each input: forward
/// kinematics, reflectors placed by `layout` in the tracker frame, `noise_sigma` metres of
/// Gaussian noise on each coordinate, poses rebuilt by Eqs. (22)-(23). Row ids "n001"...
/// number the configurations (1-based, skipped ones included).
SimulationResult SimulateMeasurements(const Mechanism& machine,
                                      const std::vector<Eigen::VectorXd>& inputs,
                                      const ReflectorLayout& layout, double noise_sigma,
                                      RandomStream& random);

/// A calibration experiment in simulation, as in the seed's Section 4.
struct ExperimentOptions {
  int levels = 6;            ///< grid levels per actuator (Eq. 24: 6)
  double range = 0.075;      ///< inputs over [-range, range] (m or rad)
  double noise_sigma = 0.0;  ///< tracker noise per reflector coordinate (m)
  /// Manufacturing errors of about this size (m); 0 measures the model as it is, with
  /// reflector frames equal to its own frames.
  double perturb = 0.0;
  double reflector_height = 0.024;  ///< platform reflectors above the joints (m), if perturbed
  /// Actuator gains off by 1 + N(0, perturb_gains^2) each (actuator_gains.h), drawn from a
  /// stream of their own (seeded from `seed`), so the geometry, the reflectors and the noise
  /// are those of the same seed without gain errors.
  double perturb_gains = 0.0;
  std::uint64_t seed = 1;
  /// The configurations to measure instead of the grid (`simulate --inputs`); then `levels`
  /// and `range` are unused and every row goes to `identify` (no checkerboard split).
  std::vector<Eigen::VectorXd> inputs;
};

struct SimulatedExperiment {
  std::unique_ptr<Mechanism> truth;  ///< the machine measured, in the data's frames
  ReflectorLayout layout;
  SimulationResult all;               ///< every reachable configuration
  MeasurementSet identify, validate;  ///< the checkerboard halves of `all`
  int skipped = 0;
};

/// Draws, in this order from one seeded stream, the perturbed machine, the reflector layout
/// and the tracker noise; measures the grid (or options.inputs); splits a grid as a
/// checkerboard. SimulationResult::configuration indexes the input list.
SimulatedExperiment SimulateExperiment(const Mechanism& model, const ExperimentOptions& options);

/// The same inputs measured without noise: FK of `machine` at each row's inputs (rows whose
/// FK fails are dropped).
MeasurementSet NoiseFreePoses(const Mechanism& machine, const MeasurementSet& rows);

}  // namespace pkmcal
