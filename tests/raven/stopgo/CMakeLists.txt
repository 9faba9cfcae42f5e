# The Stop&Go baseline (thesis Appendix A): each stage on hand-made inputs
# with known answers, the allocation discipline, and the pipeline end to
# end on simulated frames.
raven_add_test(raven_stopgo_test
  SRCS
    clustering_test.cc
    correspondence_test.cc
    feature_table_test.cc
    stopgo_allocation_test.cc
    stopgo_pipeline_test.cc
    validation_test.cc
  LINK_LIBS raven_stopgo raven_sim opencv_imgproc
)

raven_add_test(raven_stopgo_cli_test
  SRCS
    stopgo_cli_test.cc
  LINK_LIBS raven_io
)
add_dependencies(raven_stopgo_cli_test raven)
