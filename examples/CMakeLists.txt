# Examples: one idea per file. The data under data/ is made by data/make-data.sh.
add_executable(3prs_reference 3prs_reference.cpp)
target_link_libraries(3prs_reference PRIVATE
  pkmcal::framework pkmcal::mechanism_prs3 fmt::fmt pkmcal_warnings)
