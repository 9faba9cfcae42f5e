# raven_eval: scores detections against ground truth as the thesis does
# (4.4 confidence in detection, 4.5 relative errors) and writes metrics.json,
# gnuplot PNGs and report.html for `raven eval`.
raven_add_library(raven_eval
  SRCS
    options.cc
    matching.cc
    confidence.cc
    evaluate.cc
    outputs.cc
    plots.cc
  PUBLIC_LINK_LIBS
    raven_io
)
