find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

# Catch2 v2's prebuilt main has no benchmarking: our own main, compiled once.
add_library(pkmcal_catch_main STATIC catch_main.cpp)
target_link_libraries(pkmcal_catch_main PUBLIC Catch2::Catch2)
target_compile_definitions(pkmcal_catch_main PUBLIC CATCH_CONFIG_ENABLE_BENCHMARKING)

add_executable(pkmcal_tests
  support/test_machines.cpp
  framework/rotation_test.cpp
  framework/reflector_frame_test.cpp
  framework/measurement_csv_test.cpp
  framework/model_file_test.cpp
  framework/thread_pool_test.cpp
  framework/calibration_methods_test.cpp
  framework/manifold_test.cpp
  framework/calibration_plan_test.cpp
  framework/optimizer_conformance_test.cpp
  constraints/constraint_conformance_test.cpp
  mechanisms/prs3_kinematics_test.cpp
  mechanisms/prs3_validation_test.cpp
  mechanisms/prs3_benchmark_test.cpp
  mechanisms/prs3_calibration_test.cpp
  mechanisms/mechanism_conformance_test.cpp
  plugins/nlopt_optimizer_test.cpp
)
target_include_directories(pkmcal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pkmcal_tests PRIVATE
  pkmcal_catch_main pkmcal::framework pkmcal::constraints pkmcal::mechanism_prs3
  pkmcal::mechanisms pkmcal::nlopt
  fmt::fmt pkmcal_warnings)
catch_discover_tests(pkmcal_tests)

# The command line against the contract, on the project's example data.
add_test(NAME cli.contract
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:pkmcal>
          ${PROJECT_SOURCE_DIR}/examples/data)
