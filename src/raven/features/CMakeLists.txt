# raven_features: contrast point feature extraction, the four schemes of the
# thesis's Figure 4.2 (4.3.1, Appendix A.2), feeding histogram zooming (3.5)
# and the Stop&Go baseline's correspondence (A.3).
raven_add_library(raven_features
  SRCS
    contrast_features.cc
    contrast_internal.cc
    contrast_options.cc
    contrast_reference.cc
    horizontal_blur.cc
  PUBLIC_LINK_LIBS
    raven_core opencv_core opencv_imgproc
)
