# raven_calibration: the thesis's cross-hair calibration (4.5, eq. 4-1,
# Table 4.1, the 4.5.1 recommendations) and OpenCV's chessboard stereo
# calibration, both writing rig.yml for the pipeline.
raven_add_library(raven_calibration
  SRCS
    crosshair_extraction.cc
    angle_fit.cc
    crosshair_calibration.cc
    calibration_report.cc
    chessboard_calibration.cc
  PUBLIC_LINK_LIBS
    raven_core raven_io raven_source opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
    Eigen3::Eigen nlohmann_json::nlohmann_json
)

# Chessboards rendered through the simulator's cameras: kept apart so that
# the calibration library does not depend on the simulator.
raven_add_library(raven_calibration_sim
  SRCS
    synthetic_chessboard.cc
    simulated_crosshair.cc
  PUBLIC_LINK_LIBS
    raven_calibration raven_sim raven_io
)
