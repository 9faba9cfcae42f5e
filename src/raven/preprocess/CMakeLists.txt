# raven_preprocess: registration preprocessing (thesis 3.4, 4.2): vertical
# shift and roll from colour cross optimised strip bands, and their removal.
raven_add_library(raven_preprocess
  SRCS
    point_refinement.cc
    registration.cc
  PUBLIC_LINK_LIBS
    raven_band
    opencv_core
    opencv_imgproc
)
