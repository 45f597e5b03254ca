# Examples: one idea per file.
add_executable(make_example_data make_example_data.cpp)
target_link_libraries(make_example_data PRIVATE
  pkmcal::framework pkmcal::mechanism_prs3 fmt::fmt pkmcal_warnings)
