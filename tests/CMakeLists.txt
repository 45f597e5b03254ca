find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)
include(${PROJECT_SOURCE_DIR}/cmake/PkmcalTestUnity.cmake)

# Catch2 v2's prebuilt main has no benchmarking: our own main, compiled once.
add_library(pkmcal_catch_main STATIC catch_main.cpp)
target_link_libraries(pkmcal_catch_main PUBLIC Catch2::Catch2)
target_compile_definitions(pkmcal_catch_main PUBLIC CATCH_CONFIG_ENABLE_BENCHMARKING)
# The tests' own code is compiled at -O1: it needs no more to run fast, and builds faster than
# at -O3, while the code under test (the libraries) keeps the build type's optimisation.
# The benchmarks time library code, so their figures are unaffected. In a sanitizer build at
# -O0: there the instrumented code's optimisation is most of a test file's compile time
# (docs/testing.md, "Build and CI times"), while without the sanitizers -O0 saves nothing.
if(PKMCAL_SANITIZE)
  set(pkmcal_test_optimisation -O0)
else()
  set(pkmcal_test_optimisation -O1)
endif()
set(PKMCAL_TEST_OPTIMISATION_FLAG ${pkmcal_test_optimisation} CACHE STRING
  "Optimisation flag of the tests' own code (not the libraries'), except in a Debug build")
set(PKMCAL_TEST_OPTIMISATION $<$<NOT:$<CONFIG:Debug>>:${PKMCAL_TEST_OPTIMISATION_FLAG}>)
# Catch2's runner itself (its whole implementation is in this one file): -O0 compiles fastest.
target_compile_options(pkmcal_catch_main PRIVATE -O0)

# The unit tests: one list (each file a set of Catch2 test cases). They build in unity batches
# with PKMCAL_UNITY_BUILD (cmake/PkmcalTestUnity.cmake: each file keeps its own namespace).
set(pkmcal_test_sources
  framework/rotation_test.cpp
  framework/forward_kinematics_test.cpp
  framework/pose_error_test.cpp
  framework/reflector_frame_test.cpp
  framework/measurement_csv_test.cpp
  framework/measurement_csv_benchmark_test.cpp
  framework/line_scanner_test.cpp
  framework/decimal_number_test.cpp
  framework/measurement_import_test.cpp
  framework/model_file_test.cpp
  framework/mutation_gap_test.cpp
  framework/hostile_input_test.cpp
  framework/atomic_file_test.cpp
  framework/thread_pool_test.cpp
  framework/thread_pool_start_failure_test.cpp
  framework/calibration_failure_test.cpp
  framework/calibration_methods_test.cpp
  framework/cross_validation_test.cpp
  framework/manifold_test.cpp
  framework/calibration_plan_test.cpp
  framework/block_choices_test.cpp
  framework/fit_verdict_test.cpp
  framework/plan_building_test.cpp
  framework/actuator_gains_test.cpp
  framework/normal_matrix_test.cpp
  framework/optimizer_conformance_test.cpp
  framework/optimizer_control_flow_test.cpp
  framework/robust_loss_test.cpp
  framework/pose_selection_test.cpp
  constraints/constraint_conformance_test.cpp
  mechanisms/prs3_kinematics_test.cpp
  mechanisms/prs3_validation_test.cpp
  mechanisms/prs3_benchmark_test.cpp
  mechanisms/prs3_calibration_test.cpp
  mechanisms/simulation_noise_test.cpp
  mechanisms/fk_assembly_mode_test.cpp
  mechanisms/fk_warm_start_test.cpp
  mechanisms/rps3_test.cpp
  mechanisms/ups6_test.cpp
  mechanisms/delta_test.cpp
  mechanisms/limbs6_test.cpp
  mechanisms/robust_calibration_test.cpp
  plugins/nlopt_optimizer_test.cpp
  app/run_meter_test.cpp
  app/svg_writer_test.cpp
  app/progress_test.cpp
  app/measurement_input_test.cpp
  app/validation_output_test.cpp
  plugins/plugin_loader_test.cpp
  framework/parameter_store_test.cpp
)
# The simulated test machines (tests/support/test_machines.h), compiled once for the test
# executables that use them.
add_library(pkmcal_test_support STATIC support/test_machines.cpp)
target_include_directories(pkmcal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(pkmcal_test_support PRIVATE ${PKMCAL_TEST_OPTIMISATION})
target_link_libraries(pkmcal_test_support PUBLIC pkmcal_catch_main pkmcal::framework
  pkmcal::mechanism_prs3 PRIVATE fmt::fmt pkmcal_warnings)

add_executable(pkmcal_tests
  ${PROJECT_SOURCE_DIR}/app/run_meter.cpp
  ${PROJECT_SOURCE_DIR}/app/svg_writer.cpp
  ${PROJECT_SOURCE_DIR}/app/progress.cpp
  ${PROJECT_SOURCE_DIR}/app/measurement_input.cpp
  ${PROJECT_SOURCE_DIR}/app/validation_output.cpp
)
pkmcal_add_test_sources(pkmcal_tests ${pkmcal_test_sources})
target_include_directories(pkmcal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(pkmcal_tests PRIVATE ${PKMCAL_TEST_OPTIMISATION})
# (No precompiled header: in batches of eight a test file's compile time is its templates'
# instantiation, not parsing; the header cost more than it saved: docs/testing.md.)
target_link_libraries(pkmcal_tests PRIVATE
  pkmcal_catch_main pkmcal::framework pkmcal::constraints pkmcal::mechanism_prs3
  pkmcal::mechanism_rps3 pkmcal::mechanism_ups6 pkmcal::mechanisms pkmcal::nlopt
  fmt::fmt nlohmann_json::nlohmann_json pkmcal_warnings)
target_link_libraries(pkmcal_tests PRIVATE pkmcal_test_support)
catch_discover_tests(pkmcal_tests)

# The predicted pose error against a Monte Carlo with known truth (docs/uncertainty.md): its
# own executable, so it runs in parallel with the rest and builds alone.
add_executable(pkmcal_uncertainty_tests)
pkmcal_add_test_sources(pkmcal_uncertainty_tests mechanisms/pose_uncertainty_test.cpp
  mechanisms/pose_planning_test.cpp
  framework/parameter_covariance_test.cpp)
target_include_directories(pkmcal_uncertainty_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(pkmcal_uncertainty_tests PRIVATE ${PKMCAL_TEST_OPTIMISATION})
target_link_libraries(pkmcal_uncertainty_tests PRIVATE
  pkmcal_catch_main pkmcal::framework pkmcal::mechanism_prs3 pkmcal::mechanism_rps3
  pkmcal::mechanism_ups6 pkmcal::mechanisms fmt::fmt pkmcal_warnings)
target_link_libraries(pkmcal_uncertainty_tests PRIVATE pkmcal_test_support)
catch_discover_tests(pkmcal_uncertainty_tests)

# The fused floor of the 3-PRS calibration (tests/benchmarks/prs3_fused_floor.h): benchmark-only
# code at the build type's optimisation (not the tests' -O1: it is a speed reference), with the
# check that it reaches pkmcal's parameters (in ctest) and its timings (hidden tags). (-O1 would
# not build it faster: ~3/4 of its compile time is template instantiation, docs/testing.md.)
# Not in a sanitizer build (block not indented, to keep merges simple): a speed reference, whose
# check runs in the normal build's ctest.
if(NOT PKMCAL_SANITIZE)
add_executable(pkmcal_floor_tests benchmarks/prs3_fused_floor.cpp
  benchmarks/prs3_fused_floor_test.cpp)
target_include_directories(pkmcal_floor_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pkmcal_floor_tests PRIVATE
  PKMCAL_EXAMPLE_DATA="${PROJECT_SOURCE_DIR}/examples/data")
target_link_libraries(pkmcal_floor_tests PRIVATE
  pkmcal_catch_main pkmcal::framework pkmcal::constraints pkmcal::mechanism_prs3 fmt::fmt
  pkmcal_warnings)
catch_discover_tests(pkmcal_floor_tests)
endif()

# The command line against the contract, on the project's example data: one entry per section
# of cli_test.sh, so they run in parallel (each in its own temporary folder).
set(pkmcal_cli_sections csv model usage kinematics calibrate simulate bench)
if(PKMCAL_SANITIZE)
  # Under the sanitizers `bench` with its default cases takes 7 minutes (20-26 times its
  # Release time, nearly all in NLopt optimizers running to their evaluation limit): there
  # cli.bench runs its options and each method's optimizers run in parts of their own
  # (cli_test.sh, section bench-part): two-step in six, two-step+refine without the three that
  # run to their limit on it (they run in the two-step parts, through the same adapter code).
  list(TRANSFORM pkmcal_cli_sections REPLACE "^bench$" "bench-options")
  set(pkmcal_bench_parts two-step:0/6 two-step:1/6 two-step:2/6 two-step:3/6 two-step:4/6
    two-step:5/6 two-step+refine:0/1 simultaneous:0/1 full-pose:0/1)
  foreach(part ${pkmcal_bench_parts})
    string(REPLACE ":" ";" fields ${part})
    list(GET fields 0 method)
    list(GET fields 1 share)
    string(REPLACE "/" "-of-" name ${method}.${share})
    add_test(NAME cli.bench.${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:pkmcal>
              ${PROJECT_SOURCE_DIR}/examples/data bench-part)
    set(environment PKMCAL_BENCH_METHOD=${method} PKMCAL_BENCH_PART=${share})
    if(method STREQUAL "two-step+refine")
      list(APPEND environment PKMCAL_BENCH_SKIP=nlopt:LD_MMA,nlopt:LD_CCSAQ,nlopt:LN_COBYLA)
    endif()
    set_tests_properties(cli.bench.${name} PROPERTIES LABELS cli ENVIRONMENT "${environment}")
  endforeach()
endif()
foreach(section ${pkmcal_cli_sections})
  string(REPLACE "bench-options" "bench" name ${section})
  add_test(NAME cli.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:pkmcal>
            ${PROJECT_SOURCE_DIR}/examples/data ${section})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli)
endforeach()
# Held-out errors: validate --json --rows, calibrate --validate and --cross-validate, inputs
# files (simulate --inputs).
add_test(NAME cli.held_out
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/held_out_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/data)
set_tests_properties(cli.held_out PROPERTIES LABELS cli)
# Actuator gains (docs/gains.md): simulate --perturb-gains, calibrate --gains, per mechanism.
foreach(mechanism 3-PRS 3-RPS 6-UPS linear-delta rotary-delta)
  add_test(NAME cli.gains.${mechanism}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gains_test.sh $<TARGET_FILE:pkmcal> ${mechanism})
  set_tests_properties(cli.gains.${mechanism} PROPERTIES LABELS "cli;gains")
endforeach()
add_test(NAME cli.gains.stewart
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/stewart_gains_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/stewart_mocap)
set_tests_properties(cli.gains.stewart PROPERTIES LABELS "cli;gains")
# `pkmcal report` (docs/report.md): the HTML page and what calibrate --report records for it,
# for every built-in mechanism (issue #12: "a valid, self-contained HTML file for every
# built-in mechanism").
foreach(mechanism 3-PRS 3-RPS 6-UPS 6-RUS linear-delta orthoglide rotary-delta)
  add_test(NAME cli.report.${mechanism}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/report_test.sh $<TARGET_FILE:pkmcal> ${mechanism})
  set_tests_properties(cli.report.${mechanism} PROPERTIES LABELS cli)
endforeach()
# `pkmcal plan-poses` (docs/pose-planning.md): the chosen inputs file, the prediction beside
# the grid, --candidates, bad input.
add_test(NAME cli.plan_poses
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/plan_poses_test.sh $<TARGET_FILE:pkmcal>
          $<TARGET_FILE:pkmcal_test_plugin_6pus>)
set_tests_properties(cli.plan_poses PROPERTIES LABELS cli)
# `pkmcal monte-carlo` (docs/uncertainty.md): predicted against actual on known truth, one
# draw redone by hand, determinism, progress on a terminal, bad input.
add_test(NAME cli.monte_carlo
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/monte_carlo_test.sh $<TARGET_FILE:pkmcal>)
set_tests_properties(cli.monte_carlo PROPERTIES LABELS cli)
# ik --independent, plugins --json independent_coordinates (the deltas).
add_test(NAME cli.independent
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/independent_test.sh $<TARGET_FILE:pkmcal>)
set_tests_properties(cli.independent PROPERTIES LABELS cli)
# `pkmcal import` (docs/import-map.md) on the real example and on bad maps and values.
add_test(NAME cli.robust
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/robust_test.sh $<TARGET_FILE:pkmcal>
    $<TARGET_FILE:pkmcal_test_plugin_6pus>)
add_test(NAME cli.import
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/import_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/stewart_mocap)
set_tests_properties(cli.import PROPERTIES LABELS cli)

# The conformance kit (pkmcal/framework/conformance.h) on every built-in, and on faulty
# mechanisms (tests/support/wrapped_mechanism.h): its own executable, like the one above.
add_executable(pkmcal_conformance_tests)
pkmcal_add_test_sources(pkmcal_conformance_tests mechanisms/mechanism_conformance_test.cpp
  framework/conformance_test.cpp)
target_include_directories(pkmcal_conformance_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(pkmcal_conformance_tests PRIVATE ${PKMCAL_TEST_OPTIMISATION})
target_link_libraries(pkmcal_conformance_tests PRIVATE
  pkmcal_catch_main pkmcal::framework pkmcal::mechanisms fmt::fmt pkmcal_warnings)
catch_discover_tests(pkmcal_conformance_tests)
# --- Mechanism plugins: topologies, the loader, the installed package ----------------------
# Small plugins the tests load (tests/plugins/test_plugin_*.cpp) and the out-of-tree example's
# source built here too. They link no pkmcal library: they take the framework's symbols from
# the executable that loads them (pkmcal and pkmcal_tests export theirs: ENABLE_EXPORTS), so
# they run in the sanitizer build as well.
set(PKMCAL_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test-plugins)
set(pkmcal_test_plugins)
foreach(plugin no_entry other_abi older_abi other_type_size duplicate bad_topology throw_int
               6pus faults)
  set(source plugins/test_plugin_${plugin}.cpp)
  if(plugin STREQUAL "6pus")
    set(source ${PROJECT_SOURCE_DIR}/examples/out_of_tree_plugin/pus6_plugin.cpp)
  endif()
  add_library(pkmcal_test_plugin_${plugin} MODULE ${source})
  target_include_directories(pkmcal_test_plugin_${plugin} PRIVATE
    $<TARGET_PROPERTY:pkmcal_framework,INTERFACE_INCLUDE_DIRECTORIES>
    $<TARGET_PROPERTY:pkmcal_constraints,INTERFACE_INCLUDE_DIRECTORIES>
    $<TARGET_PROPERTY:pkmcal_mechanism_limbs,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(pkmcal_test_plugin_${plugin} PRIVATE Eigen3::Eigen fmt::fmt pkmcal_warnings)
  if(plugin STREQUAL "faults")  # wraps built-in mechanisms, taken from the host executable
    target_include_directories(pkmcal_test_plugin_${plugin} PRIVATE
      $<TARGET_PROPERTY:pkmcal_mechanisms,INTERFACE_INCLUDE_DIRECTORIES>
      ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  set_target_properties(pkmcal_test_plugin_${plugin} PROPERTIES
    PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PKMCAL_TEST_PLUGIN_DIR})
  pkmcal_reuse_precompiled_headers(pkmcal_test_plugin_${plugin})
  list(APPEND pkmcal_test_plugins pkmcal_test_plugin_${plugin})
endforeach()

target_link_libraries(pkmcal_tests PRIVATE pkmcal::plugin_loader)
target_compile_definitions(pkmcal_tests PRIVATE
  PKMCAL_TEST_PLUGIN_DIR="${PKMCAL_TEST_PLUGIN_DIR}")
set_target_properties(pkmcal_tests PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(pkmcal_tests ${pkmcal_test_plugins})

# The conformance kit (`check-plugin`), `plugins`' mobility, degeneracy's cause and what the
# deltas keep (tests/cli/check_plugin_test.sh), one entry per section.
foreach(section builtins plugins faults notes)
  add_test(NAME cli.check_plugin.${section}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_plugin_test.sh $<TARGET_FILE:pkmcal>
            ${PKMCAL_TEST_PLUGIN_DIR} ${section})
  set_tests_properties(cli.check_plugin.${section} PROPERTIES LABELS "cli;plugins;conformance"
    TIMEOUT 600)
endforeach()

# `pkmcal --plugin` and PKMCAL_PLUGIN_PATH: good and bad plugins through the command line, one
# entry per section of the script.
foreach(section list commands refusals)
  add_test(NAME plugins.cli.${section}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plugins/plugin_cli_test.sh $<TARGET_FILE:pkmcal>
            ${PKMCAL_TEST_PLUGIN_DIR} ${section})
  set_tests_properties(plugins.cli.${section} PROPERTIES LABELS "plugins;cli")
endforeach()
# The user's workflow on every registered mechanism, the 6-PUS plugin included: init,
# simulate, calibrate on half the rows, validate on the other half against the noise floor.
# One entry per mechanism; plugins.workflow.list fails if `plugins --json` lists another set.
set(pkmcal_workflow_mechanisms 3-PRS 3-RPS 6-UPS 6-PUS linear-delta rotary-delta
  orthoglide 6-RUS)
foreach(mechanism ${pkmcal_workflow_mechanisms})
  add_test(NAME plugins.workflow.${mechanism}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plugins/mechanism_workflow_test.sh
            $<TARGET_FILE:pkmcal> ${PKMCAL_TEST_PLUGIN_DIR} ${mechanism})
  set_tests_properties(plugins.workflow.${mechanism} PROPERTIES LABELS "plugins;workflow" TIMEOUT 300)
endforeach()
# The same through the plugin API: the out-of-tree 6-PUS declares its inputs.
add_test(NAME plugins.gains.6-PUS
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gains_test.sh $<TARGET_FILE:pkmcal> 6-PUS
          ${PKMCAL_TEST_PLUGIN_DIR})
set_tests_properties(plugins.gains.6-PUS PROPERTIES LABELS "plugins;gains")
add_test(NAME plugins.workflow.list
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plugins/mechanism_workflow_test.sh
          $<TARGET_FILE:pkmcal> ${PKMCAL_TEST_PLUGIN_DIR} --list ${pkmcal_workflow_mechanisms})
set_tests_properties(plugins.workflow.list PROPERTIES LABELS "plugins;workflow")
# The installed package from outside, in two parts, each installing this build into its own
# temporary prefix: `plugin` builds examples/out_of_tree_plugin against it and calibrates a
# simulated 6-PUS through the plugin; `app` checks the version file and builds an application
# with the nlopt component. Skipped (exit 77) in a sanitizer build, whose archives a plugin
# cannot link on its own.
foreach(part plugin app)
  add_test(NAME plugins.install.${part}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plugins/plugin_install_test.sh --part ${part}
            ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND} ${CMAKE_GENERATOR}
            ${CMAKE_CXX_COMPILER} $<BOOL:${PKMCAL_SANITIZE}>)
  set_tests_properties(plugins.install.${part} PROPERTIES
    LABELS "plugins;install" SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()
# An application from outside: examples/application against the installed package, linking
# pkmcal::mechanisms alone.
add_test(NAME install.application
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/application_test.sh
          ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND} ${CMAKE_GENERATOR}
          ${CMAKE_CXX_COMPILER} $<BOOL:${PKMCAL_SANITIZE}>)
set_tests_properties(install.application PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
  LABELS install)

# Hostile inputs through the command line: outputs (symbolic links, devices, read-only and
# clashing targets, all-or-none), models (nesting, numbers, duplicated keys) and CSV files
# (UTF-8, long fields, devices), one entry per section.
foreach(section outputs models csv)
  add_test(NAME cli.hostile.${section}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_input_test.sh $<TARGET_FILE:pkmcal>
            ${PROJECT_SOURCE_DIR}/examples/data ${PKMCAL_TEST_PLUGIN_DIR} ${section})
  set_tests_properties(cli.hostile.${section} PROPERTIES LABELS cli TIMEOUT 600)
endforeach()

# Hostile inputs: calibrations that reach no solution, strict numbers, --threads bounds, a
# plugin that throws an int, absurd rows (tests/cli/calibrate_failure_test.sh).
add_test(NAME cli.calibrate_failure
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/calibrate_failure_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/data ${PKMCAL_TEST_PLUGIN_DIR})
set_tests_properties(cli.calibrate_failure PROPERTIES LABELS cli TIMEOUT 600)
# calibrate --fix, --prior, --sigma and the fit verdict (tests/cli/fit_verdict_test.sh).
add_test(NAME cli.fit_verdict
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fit_verdict_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/data)
set_tests_properties(cli.fit_verdict PROPERTIES LABELS cli TIMEOUT 600)
