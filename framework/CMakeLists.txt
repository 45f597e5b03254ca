# pkmcal::framework — the mechanism-independent core: poses and rotations, reflector frames,
# measurement and model files, the Mechanism interface and its registry, forward kinematics
# by Newton on closure equations, pose-error statistics.
add_library(pkmcal_framework
  src/error.cpp
  src/rotation.cpp
  src/reflector_frame.cpp
  src/measurement_csv.cpp
  src/inputs_csv.cpp
  src/measurement_import.cpp
  src/model_node.cpp
  src/model_file.cpp
  src/atomic_file.cpp
  src/mechanism.cpp
  src/mechanism_registry.cpp
  src/topology.cpp
  src/forward_kinematics.cpp
  src/pose_error.cpp
  src/simulation.cpp
  src/manifold.cpp
  src/parameter_block.cpp
  src/robust_loss.cpp
  src/least_squares_problem.cpp
  src/optimizer.cpp
  src/optimizer_registry.cpp
  src/identification_analysis.cpp
  src/calibration_plan.cpp
  src/parameter_covariance.cpp
  src/pose_uncertainty.cpp
  src/pose_selection.cpp
  src/block_choices.cpp
  src/fit_record.cpp
  src/fit_verdict.cpp
  src/residual_noise.cpp
  src/calibration.cpp
  src/robust_calibration.cpp
  src/calibration_methods.cpp
  src/cross_validation.cpp
  src/plan_building.cpp
  src/actuated_constraint.cpp
  src/actuator_gains.cpp
  src/explicit_nominal.cpp
  src/thread_pool.cpp
  src/identifiability.cpp
  src/conformance.cpp
)
add_library(pkmcal::framework ALIAS pkmcal_framework)
target_include_directories(pkmcal_framework PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_framework
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE fmt::fmt $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> Boost::graph pkmcal_warnings)
# (nlohmann-json is header-only and used inside the library alone: consumers of the installed
# package do not need it. Install rules and the package: the top-level CMakeLists.txt.)
pkmcal_precompile_headers(pkmcal_framework)
