# raven_pipeline: the RavenVision pipeline of thesis Figure 3.1, stage by stage.
raven_add_library(raven_pipeline
  SRCS
    frame_pipeline.cc
    raven_pipeline.cc
    runner.cc
  PUBLIC_LINK_LIBS
    raven_core raven_io raven_preprocess raven_features raven_cluster raven_match raven_range
    raven_source raven_view opencv_videoio
)
