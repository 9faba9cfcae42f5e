# raven_match: feature group correspondence (thesis 3.6) by colour cross optimisation.
raven_add_library(raven_match
  SRCS
    feature_group_correspondence.cc
    road_patch.cc
    depth_edge.cc
    left_right_check.cc
    patch_check.cc
  PUBLIC_LINK_LIBS
    raven_band opencv_core
)
