raven_add_test(raven_preprocess_test
  SRCS
    registration_test.cc
  LINK_LIBS raven_preprocess raven_sim opencv_imgproc opencv_imgcodecs
)
