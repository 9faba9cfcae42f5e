raven_add_test(raven_match_test
  SRCS
    feature_group_correspondence_test.cc
    road_patch_test.cc
    depth_edge_test.cc
    left_right_check_test.cc
    patch_check_test.cc
  LINK_LIBS raven_match opencv_imgproc
)
