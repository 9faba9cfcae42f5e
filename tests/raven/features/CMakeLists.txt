raven_add_test(raven_features_test
  SRCS
    colour_classifier_test.cc
    contrast_allocation_test.cc
    contrast_class_test.cc
    contrast_features_test.cc
    contrast_options_test.cc
    horizontal_blur_test.cc
  LINK_LIBS raven_features opencv_imgproc
)
