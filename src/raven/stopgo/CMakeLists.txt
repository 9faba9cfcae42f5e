# raven_stopgo: the Stop&Go baseline of thesis Appendix A - pixel
# classification of both images into the feature table of Figure A.2 (A.2,
# reusing raven_features' classifiers), correspondence (A.3), data
# validation (A.4) and clustering by range (A.5) - behind the FramePipeline
# interface that `raven run --pipeline stopgo` drives.
raven_add_library(raven_stopgo
  SRCS
    clustering.cc
    correspondence.cc
    feature_table.cc
    stopgo_pipeline.cc
    validation.cc
  PUBLIC_LINK_LIBS
    raven_core raven_features raven_range raven_pipeline opencv_core
)
