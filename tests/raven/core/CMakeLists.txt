raven_add_test(raven_core_test
  SRCS
    rig_test.cc
    view_angle_model_test.cc
    stereo_geometry_test.cc
    supplementary_gray_test.cc
  LINK_LIBS raven_core
)
