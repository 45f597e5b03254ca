# The built-in mechanism plugins. Each is written as an outside plugin would be: against the
# public headers of pkmcal::framework only.
add_library(pkmcal_mechanism_prs3
  prs3/src/prs3_geometry.cpp
  prs3/src/prs3_inverse_kinematics.cpp
  prs3/src/prs3_mechanism.cpp
  prs3/src/prs3_calibration.cpp
)
add_library(pkmcal::mechanism_prs3 ALIAS pkmcal_mechanism_prs3)
target_include_directories(pkmcal_mechanism_prs3 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/prs3/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_mechanism_prs3
  PUBLIC pkmcal::framework pkmcal::constraints
  PRIVATE fmt::fmt pkmcal_warnings)

add_library(pkmcal_mechanism_rps3
  rps3/src/rps3_geometry.cpp
  rps3/src/rps3_inverse_kinematics.cpp
  rps3/src/rps3_mechanism.cpp
  rps3/src/rps3_calibration.cpp
)
add_library(pkmcal::mechanism_rps3 ALIAS pkmcal_mechanism_rps3)
target_include_directories(pkmcal_mechanism_rps3 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/rps3/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_mechanism_rps3
  PUBLIC pkmcal::framework pkmcal::constraints
  PRIVATE fmt::fmt pkmcal_warnings)

add_library(pkmcal_mechanism_ups6
  ups6/src/ups6_geometry.cpp
  ups6/src/ups6_mechanism.cpp
  ups6/src/ups6_calibration.cpp
)
add_library(pkmcal::mechanism_ups6 ALIAS pkmcal_mechanism_ups6)
target_include_directories(pkmcal_mechanism_ups6 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/ups6/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_mechanism_ups6
  PUBLIC pkmcal::framework pkmcal::constraints
  PRIVATE fmt::fmt pkmcal_warnings)

# Mechanisms declared by their limbs (a sphere whose centre or radius moves with the input), and
# the two deltas, the Orthoglide and the 6-RUS declared so.
add_library(pkmcal_mechanism_limbs
  limbs/src/sphere_limbs.cpp
  limbs/src/sphere_limbs_plan.cpp
  linear_delta/src/linear_delta.cpp
  rotary_delta/src/rotary_delta.cpp
  orthoglide/src/orthoglide.cpp
  rus6/src/rus6.cpp
)
add_library(pkmcal::mechanism_limbs ALIAS pkmcal_mechanism_limbs)
target_include_directories(pkmcal_mechanism_limbs PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/limbs/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/linear_delta/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/rotary_delta/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/orthoglide/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/rus6/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_mechanism_limbs
  PUBLIC pkmcal::framework pkmcal::constraints
  PRIVATE fmt::fmt pkmcal_warnings)

# Registers every built-in mechanism with a registry (explicitly: no static initialisers).
add_library(pkmcal_mechanisms src/builtin_mechanisms.cpp)
add_library(pkmcal::mechanisms ALIAS pkmcal_mechanisms)
target_include_directories(pkmcal_mechanisms PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_mechanisms
  PUBLIC pkmcal::framework
  PUBLIC pkmcal::mechanism_prs3 pkmcal::mechanism_rps3 pkmcal::mechanism_ups6
  pkmcal::mechanism_limbs
  PRIVATE pkmcal_warnings)
foreach(target pkmcal_mechanism_prs3 pkmcal_mechanism_rps3 pkmcal_mechanism_ups6 pkmcal_mechanism_limbs
    pkmcal_mechanisms)
  pkmcal_reuse_precompiled_headers(${target})
endforeach()
