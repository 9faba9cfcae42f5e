# raven_view: drawing objects for the annotated video and the live display.
raven_add_library(raven_view
  SRCS
    annotate.cc
  PUBLIC_LINK_LIBS
    raven_io opencv_imgproc
)
