raven_add_test(raven_range_test
  SRCS
    depth_mapping_test.cc
  LINK_LIBS raven_range
)
