# raven_cluster: feature clustering by histogram zooming (thesis 3.5, 4.3.2),
# with the blocking remedies of 4.3.3 (fusing by range) and 4.5.1 (keep only
# the largest of overlapping windows). Input: the right image's FeatureSet
# (raven/features/feature_set.h, header only; raven_features is not linked).
# opencv_imgproc only for cv::integral (SIMD summed-area table).
raven_add_library(raven_cluster
  SRCS
    feature_integral.cc
    window_merge.cc
    window_fit.cc
    subpixel_edges.cc
    histogram_zoom.cc
  PUBLIC_LINK_LIBS
    opencv_core
  PRIVATE_LINK_LIBS
    opencv_imgproc
)
