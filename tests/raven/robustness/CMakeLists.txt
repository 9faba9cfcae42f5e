# Robustness (issue 10): bad input end to end through the raven binary and at
# the library boundary, the fuzzers' seeds and regressions replayed, a
# bounded soak with resident memory sampled, and the threaded parts for TSan.

# Every bad input of the issue's list, end to end: exit status, one line on
# stderr naming the file and the field/line/frame, no crash, no hang, no
# half-written output.
raven_add_test(raven_robustness_cli_test
  SRCS
    bad_input_cli_test.cc
  LINK_LIBS
    raven_io opencv_imgcodecs
)
add_dependencies(raven_robustness_cli_test raven)

# The same cases at the library boundary (rig files, JSON lines, image
# bytes, the pipeline on odd frames) and the corpora of fuzz/ replayed.
raven_add_test(raven_robustness_library_test
  SRCS
    bad_input_library_test.cc
    fuzz_replay_test.cc
  LINK_LIBS
    raven_fuzz_targets raven_io raven_source raven_pipeline
)

# A bounded soak: random and simulated frames through the pipeline,
# resident memory sampled from /proc/self/statm (RAVEN_SOAK_FRAMES sets the
# length; scripts/soak.sh runs the long one).
raven_add_test(raven_robustness_soak_test
  SRCS
    soak_test.cc
  LINK_LIBS
    raven_pipeline raven_sim
)

# The threaded parts (the dense matcher's worker pool), small enough to run
# under ThreadSanitizer in CI (scripts/test.sh, build-tsan).
raven_add_test(raven_robustness_threads_test
  SRCS
    threads_test.cc
  LINK_LIBS
    raven_dense
)
