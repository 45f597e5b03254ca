# pkmcal::constraints — the geometric primitives (plane, line, sphere) as residuals with
# analytic Jacobians, written against pkmcal::framework's Constraint interface.
add_library(pkmcal_constraints src/constraints.cpp src/points_on_three_planes.cpp
  src/plane_frame.cpp src/point_on_swinging_sphere.cpp)
add_library(pkmcal::constraints ALIAS pkmcal_constraints)
target_include_directories(pkmcal_constraints PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pkmcal_constraints PUBLIC pkmcal::framework PRIVATE fmt::fmt pkmcal_warnings)
pkmcal_reuse_precompiled_headers(pkmcal_constraints)
