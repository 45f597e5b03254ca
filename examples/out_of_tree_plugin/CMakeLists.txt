# A pkmcal mechanism plugin built outside the pkmcal tree, against an installed pkmcal:
#
#   cmake -S examples/out_of_tree_plugin -B build-6pus -DCMAKE_PREFIX_PATH=/where/pkmcal/is
#   cmake --build build-6pus
#   pkmcal --plugin build-6pus/libpkmcal_6pus.so plugins
cmake_minimum_required(VERSION 3.25)
project(pkmcal_6pus_plugin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(pkmcal 0.1 CONFIG REQUIRED)

# A MODULE library: loaded at run time with dlopen, never linked against.
add_library(pkmcal_6pus MODULE pus6_plugin.cpp)
target_link_libraries(pkmcal_6pus PRIVATE pkmcal::mechanism_limbs)
