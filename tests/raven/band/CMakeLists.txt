raven_add_test(raven_band_test
  SRCS
    colour_band_test.cc
  LINK_LIBS raven_band opencv_imgproc
)
