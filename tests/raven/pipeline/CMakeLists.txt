raven_add_test(raven_pipeline_test
  SRCS
    raven_pipeline_test.cc
  LINK_LIBS raven_pipeline raven_sim raven_eval
)
