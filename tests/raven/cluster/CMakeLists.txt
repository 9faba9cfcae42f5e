raven_add_test(raven_cluster_test
  SRCS
    feature_integral_test.cc
    histogram_zoom_test.cc
    no_allocation_test.cc
    window_fit_test.cc
    subpixel_edges_test.cc
    window_merge_test.cc
  LINK_LIBS raven_cluster opencv_imgproc
)
