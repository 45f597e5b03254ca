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

# Dependencies: Debian packages only (scripts/install-deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt 9 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS graph)
find_package(Threads REQUIRED)
find_package(NLopt 2.7 REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)

# Warnings are errors on the project's own code; dependency headers are system headers.
add_library(pkmcal_warnings INTERFACE)
target_compile_options(pkmcal_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
if(PKMCAL_SANITIZE)
  target_compile_options(pkmcal_warnings INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(pkmcal_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(framework)
add_subdirectory(constraints)
add_subdirectory(mechanisms)
add_subdirectory(plugins)
add_subdirectory(app)
add_subdirectory(examples)

if(PKMCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
