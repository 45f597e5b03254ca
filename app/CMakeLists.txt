# The pkmcal command line (contract section 3). CLI11 is included by main.cpp alone and
# nlohmann-json by the command sources alone: both are heavy headers.
add_executable(pkmcal
  main.cpp
  command_support.cpp
  validate_command.cpp
  validation_output.cpp
  kinematics_commands.cpp
  simulate_command.cpp
  calibrate_command.cpp
  held_out_errors.cpp
  robust_options.cpp
  fit_report.cpp
  bench_command.cpp
  run_meter.cpp
  plugins_command.cpp
  import_command.cpp
  report_record.cpp
  svg_writer.cpp
  report_command.cpp
  predict_command.cpp
  report_covariance.cpp
  check_plugin_command.cpp
  plan_poses_command.cpp
  progress.cpp
  measurement_input.cpp
  monte_carlo_command.cpp
)
target_link_libraries(pkmcal PRIVATE
  pkmcal::framework pkmcal::mechanisms pkmcal::nlopt pkmcal::plugin_loader
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json pkmcal_warnings)
set_target_properties(pkmcal PROPERTIES ENABLE_EXPORTS ON)
pkmcal_precompile_headers(pkmcal JSON)
# One translation unit per batch of command sources: each instantiates much the same
# nlohmann-json and fmt code, which a unity build compiles once per batch instead of once per
# source (measured: 103 s of CPU for the nine sources alone, 45 s in two batches).
set_target_properties(pkmcal PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
# The command line's own code (options, files, JSON and text output) at -O2 in Release, not
# -O3: the numerical work is in the libraries, which keep -O3; -O3 on these sources only made
# the fresh build slower (docs/testing.md, "Build and CI times").
target_compile_options(pkmcal PRIVATE $<$<CONFIG:Release>:-O2>)
