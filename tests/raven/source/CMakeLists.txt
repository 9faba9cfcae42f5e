raven_add_test(raven_source_test
  SRCS
    camera_source_test.cc
    image_folder_source_test.cc
    image_header_test.cc
    stereo_source_test.cc
    video_source_test.cc
  LINK_LIBS raven_source
)
