cmake_minimum_required(VERSION 3.25)
project(pkmcal VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Geometric kinematic calibration of parallel kinematic machines")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PKMCAL_BUILD_TESTS "Build the test suite" ON)
option(PKMCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Off by default so that a newer compiler's new warnings never break a user's build; CI and
# developers build with -DPKMCAL_WERROR=ON (scripts/build.sh passes it when PKMCAL_WERROR=1).
option(PKMCAL_WERROR "Treat the project's compiler warnings as errors" OFF)
# Precompiled headers (Eigen, fmt, the standard library; Catch2 for the tests, nlohmann-json
# for the command line): parsed once per target instead of once per source.
option(PKMCAL_PRECOMPILED_HEADERS "Precompile the heavy common headers" ON)
# Unity builds of the libraries: their sources compiled eight to a translation unit, so the
# headers and templates they share are compiled once per batch (measured on a fresh build of the
# libraries: 284 s of CPU plain, 203 s in unity batches). Off for a faster edit-compile loop.
option(PKMCAL_UNITY_BUILD "Compile the libraries' sources in batches (unity build)" ON)
option(PKMCAL_FUZZ "Build the libFuzzer harnesses (tests/fuzz; clang only; scripts/fuzz.sh)" OFF)

# Dependencies: Debian packages only (scripts/install-deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt 9 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS graph)
find_package(Threads REQUIRED)
find_package(NLopt 2.7 REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)

# Warnings on the project's own code (errors with PKMCAL_WERROR); dependency headers are
# system headers. (BUILD_INTERFACE: the static libraries link it privately, so it is exported
# with them, but empty: these flags are for this build only.)
add_library(pkmcal_warnings INTERFACE)
target_compile_options(pkmcal_warnings INTERFACE
  "$<BUILD_INTERFACE:-Wall;-Wextra;-Wpedantic;$<$<BOOL:${PKMCAL_WERROR}>:-Werror>>")
# Fuzzing: every library of the project with coverage instrumentation for libFuzzer plus ASan
# and UBSan (errors abort, so libFuzzer sees them as crashes); the harnesses add the fuzzer's
# main (tests/fuzz/CMakeLists.txt). Alone (scripts/fuzz.sh's build-fuzz/) or together with
# PKMCAL_SANITIZE and the tests: one clang build serving both the sanitizer pass and the fuzz
# harnesses (.ci/run; the coverage hooks are no-ops outside libFuzzer), so CI compiles the
# libraries once instead of twice.
if(PKMCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PKMCAL_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
      "configure a separate build directory with -DCMAKE_CXX_COMPILER=clang++-14 "
      "(scripts/fuzz.sh does)")
  endif()
  target_compile_options(pkmcal_warnings INTERFACE
    "$<BUILD_INTERFACE:-fsanitize=fuzzer-no-link,address,undefined;-fno-omit-frame-pointer;-fno-sanitize-recover=all>"
    "$<BUILD_INTERFACE:-fsanitize-coverage-ignorelist=${PROJECT_SOURCE_DIR}/cmake/fuzz-coverage-ignorelist.txt>")
  target_link_options(pkmcal_warnings INTERFACE "$<BUILD_INTERFACE:-fsanitize=address,undefined>")
elseif(PKMCAL_SANITIZE)
  target_compile_options(pkmcal_warnings INTERFACE
    "$<BUILD_INTERFACE:-fsanitize=address,undefined;-fno-omit-frame-pointer;-fno-sanitize-recover=all>")
  target_link_options(pkmcal_warnings INTERFACE "$<BUILD_INTERFACE:-fsanitize=address,undefined>")
endif()

include(cmake/PkmcalPrecompiledHeaders.cmake)

# The libraries build in unity batches (PKMCAL_UNITY_BUILD); the command line sets its own
# (app/CMakeLists.txt); examples and tests compile source by source.
set(CMAKE_UNITY_BUILD ${PKMCAL_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
add_subdirectory(framework)
add_subdirectory(constraints)
add_subdirectory(mechanisms)
add_subdirectory(plugins)
set(CMAKE_UNITY_BUILD OFF)
add_subdirectory(app)
# (Not in a sanitizer build: no test runs the examples' programs there.)
if(NOT PKMCAL_SANITIZE)
  add_subdirectory(examples)
endif()

if(PKMCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The fuzz harnesses: libFuzzer executables with PKMCAL_FUZZ, else (with the tests) replayers
# that run the committed regression inputs and seeds through the same harness code in ctest.
if(PKMCAL_FUZZ OR PKMCAL_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()

# --- Install: the pkmcal executable, and the framework as a CMake package ------------------
# A separate project does find_package(pkmcal CONFIG REQUIRED) and links pkmcal:: targets
# (examples/out_of_tree_plugin, docs/plugin-guide.md). Install from a non-sanitized build.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(PKMCAL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pkmcal)
set(PKMCAL_EXPORTED_LIBRARIES
  pkmcal_framework pkmcal_constraints pkmcal_mechanism_prs3 pkmcal_mechanism_rps3
  pkmcal_mechanism_ups6 pkmcal_mechanism_limbs pkmcal_mechanisms pkmcal_plugin_loader)
# Static libraries that plugins (shared libraries) link: position-independent code.
set_target_properties(${PKMCAL_EXPORTED_LIBRARIES} pkmcal_nlopt PROPERTIES
  POSITION_INDEPENDENT_CODE ON)
set_target_properties(pkmcal_framework PROPERTIES EXPORT_NAME framework)
set_target_properties(pkmcal_constraints PROPERTIES EXPORT_NAME constraints)
set_target_properties(pkmcal_mechanism_prs3 PROPERTIES EXPORT_NAME mechanism_prs3)
set_target_properties(pkmcal_mechanism_rps3 PROPERTIES EXPORT_NAME mechanism_rps3)
set_target_properties(pkmcal_mechanism_ups6 PROPERTIES EXPORT_NAME mechanism_ups6)
set_target_properties(pkmcal_mechanism_limbs PROPERTIES EXPORT_NAME mechanism_limbs)
set_target_properties(pkmcal_mechanisms PROPERTIES EXPORT_NAME mechanisms)
set_target_properties(pkmcal_plugin_loader PROPERTIES EXPORT_NAME plugin_loader)
set_target_properties(pkmcal_nlopt PROPERTIES EXPORT_NAME nlopt)
set_target_properties(pkmcal_warnings PROPERTIES EXPORT_NAME build_flags)
install(TARGETS pkmcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${PKMCAL_EXPORTED_LIBRARIES} pkmcal_warnings EXPORT pkmcalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS pkmcal_nlopt EXPORT pkmcalNloptTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# Public headers under include/pkmcal/<area>/.
foreach(headers framework/include constraints/include mechanisms/include
                mechanisms/prs3/include mechanisms/rps3/include mechanisms/ups6/include
                mechanisms/limbs/include mechanisms/linear_delta/include
                mechanisms/rotary_delta/include mechanisms/orthoglide/include
                mechanisms/rus6/include
                plugins/loader/include plugins/nlopt/include)
  install(DIRECTORY ${headers}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
    FILES_MATCHING PATTERN "*.h")
endforeach()
install(EXPORT pkmcalTargets NAMESPACE pkmcal:: DESTINATION ${PKMCAL_INSTALL_CMAKEDIR})
install(EXPORT pkmcalNloptTargets NAMESPACE pkmcal:: DESTINATION ${PKMCAL_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/pkmcalConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pkmcalConfig.cmake INSTALL_DESTINATION ${PKMCAL_INSTALL_CMAKEDIR})
# 0.x: a new minor version may break plugins (they also check the plugin ABI when loaded).
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pkmcalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pkmcalConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/pkmcalConfigVersion.cmake
  DESTINATION ${PKMCAL_INSTALL_CMAKEDIR})
if(PKMCAL_SANITIZE)
  install(CODE "message(WARNING \"pkmcal: installing a sanitized build: plugins built \
against it need the sanitizer runtime; install from a build without PKMCAL_SANITIZE\")")
endif()
