raven_add_test(raven_calibration_test
  SRCS
    angle_fit_test.cc
    crosshair_extraction_test.cc
    crosshair_calibration_test.cc
    chessboard_calibration_test.cc
    calibration_report_test.cc
  LINK_LIBS raven_calibration raven_sim nlohmann_json::nlohmann_json
)

# The CLI tests run the built program.
raven_add_test(raven_calibrate_cli_test
  SRCS
    cmd_calibrate_test.cc
  LINK_LIBS raven_io nlohmann_json::nlohmann_json
)
add_dependencies(raven_calibrate_cli_test raven)

raven_add_test(raven_calibration_sim_test
  SRCS
    synthetic_chessboard_test.cc
  LINK_LIBS raven_calibration_sim
)
