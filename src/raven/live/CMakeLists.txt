# raven_live: live operation (thesis 3.2, 3.3, 4.5): the heads-up display and
# top-down map, the calibration-mode view with the red cross-hairs and the
# live registration readout, the sequence recorder, and the highgui window.
# The pipelined capture/process/output runtime itself is RunPipeline's
# (raven/pipeline/runner.h, RunOptions::pipelined).
raven_add_library(raven_live
  SRCS
    calibration_view.cc
    hud.cc
    live_display.cc
    recorder.cc
  PUBLIC_LINK_LIBS
    raven_core raven_io raven_view raven_pipeline raven_preprocess opencv_imgproc opencv_imgcodecs
    opencv_highgui
)
