# The dense matcher's tests: kernels bit-exact against the references,
# winners, filling, outputs, metrics, the matcher on synthetic pairs, the
# Aloe quality goal, and `raven disparity` end to end.
raven_add_test(raven_dense_test
  SRCS
    aloe_test.cc
    cmd_disparity_test.cc
    dense_matcher_test.cc
    dense_metrics_test.cc
    dense_outputs_test.cc
    disparity_select_test.cc
    hole_fill_test.cc
    pfm_test.cc
    pyramid_test.cc
    sgm_test.cc
    warm_allocation_test.cc
  LINK_LIBS raven_dense raven_io
)
# The CLI tests run the raven binary.
add_dependencies(raven_dense_test raven)
