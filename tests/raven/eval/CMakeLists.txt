raven_add_test(raven_eval_test
  SRCS
    matching_test.cc
    confidence_test.cc
    evaluate_test.cc
    outputs_test.cc
    cmd_eval_test.cc
  LINK_LIBS raven_eval
)
# The CLI tests run the raven binary.
add_dependencies(raven_eval_test raven)
