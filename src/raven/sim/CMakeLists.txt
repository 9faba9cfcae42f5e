# raven_sim: the synthetic stereo drive with exact ground truth (`raven simulate`).
# Ray casting through each camera's true optics (OpenCV pinhole + distortion),
# the thesis's road signs drawn with OpenCV, truth in CONTRACT's truth.jsonl.
raven_add_library(raven_sim
  SRCS
    noise.cc
    optics.cc
    sign_drawing.cc
    scene.cc
    scenario.cc
    scene_builder.cc
    renderer.cc
    simulate.cc
  PUBLIC_LINK_LIBS
    raven_io raven_core opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
)
