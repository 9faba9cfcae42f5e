raven_add_test(raven_live_test
  SRCS
    calibration_view_test.cc
    hud_test.cc
    recorder_test.cc
    runtime_test.cc
  LINK_LIBS raven_live raven_pipeline raven_sim raven_source
)
# The CLI end to end: signals, --record, --show under xvfb-run (needs the
# raven binary; the tests skip when it is absent).
raven_add_test(raven_live_cli_test
  SRCS
    live_cli_test.cc
  LINK_LIBS raven_io raven_live
)
