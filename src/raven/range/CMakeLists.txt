# raven_range: depth mapping of corresponded windows (thesis 3.7, 4.3.2, A.4).
raven_add_library(raven_range
  SRCS
    depth_mapping.cc
  PUBLIC_LINK_LIBS
    raven_core
)
