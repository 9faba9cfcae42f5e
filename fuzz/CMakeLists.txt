# Fuzzing (issue 10). The targets as plain functions (targets.h) are a
# library the test suite replays the corpora with; the libFuzzer programs
# are built only with -DRAVEN_FUZZ=ON and clang (scripts/fuzz.sh does both,
# in build-fuzz), where every raven library is instrumented for coverage.
raven_add_library(raven_fuzz_targets
  SRCS
    targets.cc
  PUBLIC_LINK_LIBS
    raven_io raven_source raven_pipeline
)
target_include_directories(raven_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

if(RAVEN_FUZZ)
  foreach(name rig_file truth_lines detection_lines image_source pipeline)
    add_executable(fuzz_${name} fuzz_${name}.cc)
    target_link_libraries(fuzz_${name} PRIVATE raven_fuzz_targets)
    target_compile_options(fuzz_${name} PRIVATE ${RAVEN_WARNINGS} ${RAVEN_FUZZ_FLAGS})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${RAVEN_FUZZ_FLAGS})
  endforeach()
endif()
