# raven_band: colour bands and colour cross optimisation (thesis 3.4, Figure 3.7),
# shared by registration preprocessing and feature group correspondence.
raven_add_library(raven_band
  SRCS
    colour_band.cc
  PUBLIC_LINK_LIBS
    opencv_core
)
