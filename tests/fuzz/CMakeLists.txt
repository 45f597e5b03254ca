# Fuzz harnesses of the input readers (docs/fuzzing.md).
#
# A harness NAME is the source NAME_fuzz.cpp defining LLVMFuzzerTestOneInput, its seeds in
# corpus/NAME/ and its regression inputs in regressions/NAME/. Adding one is adding its name
# here. Optional, per harness: PKMCAL_FUZZ_SEEDS_NAME, a glob of seeds from examples/
# (relative to the source tree); PKMCAL_FUZZ_MAX_LEN_NAME, libFuzzer's -max_len (default
# 4096 bytes); PKMCAL_FUZZ_LIBRARIES_NAME, libraries beyond the common ones below.
set(PKMCAL_FUZZ_HARNESSES
  measurement_csv
  model_file
  import_map
)
set(PKMCAL_FUZZ_SEEDS_measurement_csv "examples/data/*.csv")
# A header and a few rows; longer inputs only slow it (more rows add no new paths).
set(PKMCAL_FUZZ_MAX_LEN_measurement_csv 1024)
set(PKMCAL_FUZZ_SEEDS_model_file "examples/data/*.json")
set(PKMCAL_FUZZ_SEEDS_import_map "examples/*/map.json")

# What every harness links: the readers (the framework) and the fuzz support header; the
# model-file harness also builds machines, so it adds the built-in mechanisms (below).
set(pkmcal_fuzz_libraries pkmcal::framework fmt::fmt pkmcal_warnings)
set(PKMCAL_FUZZ_LIBRARIES_model_file pkmcal::mechanisms)

if(PKMCAL_FUZZ)
  # libFuzzer executables bin/pkmcal_fuzz_NAME, built together by the target pkmcal_fuzz.
  # bin/fuzz-harnesses.txt lists "NAME<TAB>EXECUTABLE<TAB>SEEDS-GLOB-or--<TAB>MAX-LEN" for
  # scripts/fuzz.sh.
  add_custom_target(pkmcal_fuzz)
  set(harness_list "")
  foreach(name IN LISTS PKMCAL_FUZZ_HARNESSES)
    add_executable(pkmcal_fuzz_${name} ${name}_fuzz.cpp)
    target_include_directories(pkmcal_fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(pkmcal_fuzz_${name} PRIVATE ${pkmcal_fuzz_libraries}
      ${PKMCAL_FUZZ_LIBRARIES_${name}})
    target_compile_options(pkmcal_fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(pkmcal_fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(pkmcal_fuzz pkmcal_fuzz_${name})
    set(seeds "-")  # (not empty: read in scripts/fuzz.sh would merge two tabs)
    if(PKMCAL_FUZZ_SEEDS_${name})
      set(seeds "${PKMCAL_FUZZ_SEEDS_${name}}")
    endif()
    set(max_len 4096)
    if(PKMCAL_FUZZ_MAX_LEN_${name})
      set(max_len ${PKMCAL_FUZZ_MAX_LEN_${name}})
    endif()
    string(APPEND harness_list "${name}\t$<TARGET_FILE:pkmcal_fuzz_${name}>\t"
      "${seeds}\t${max_len}\n")
  endforeach()
  file(GENERATE OUTPUT ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/fuzz-harnesses.txt
    CONTENT "${harness_list}")
endif()
if(PKMCAL_BUILD_TESTS)
  # The same harness code, built by the normal compiler with a main that runs files through
  # it: ctest replays every regression input, the seeds and the examples (fuzz.regressions.*).
  # (Also beside the libFuzzer executables in a build with PKMCAL_FUZZ and the tests.)
  foreach(name IN LISTS PKMCAL_FUZZ_HARNESSES)
    add_executable(pkmcal_fuzz_replay_${name} ${name}_fuzz.cpp replay_main.cpp)
    target_include_directories(pkmcal_fuzz_replay_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(pkmcal_fuzz_replay_${name} PRIVATE ${pkmcal_fuzz_libraries}
      ${PKMCAL_FUZZ_LIBRARIES_${name}})
    set(examples "")
    if(PKMCAL_FUZZ_SEEDS_${name})
      file(GLOB examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${PKMCAL_FUZZ_SEEDS_${name}})
    endif()
    add_test(NAME fuzz.regressions.${name}
      COMMAND pkmcal_fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
              ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${examples})
  endforeach()
endif()
