raven_add_test(raven_preprocess_test
  SRCS
    point_refinement_test.cc
    registration_test.cc
  LINK_LIBS raven_preprocess raven_sim opencv_imgproc opencv_imgcodecs
)

raven_add_test(raven_register_cli_test
  SRCS
    register_cli_test.cc
  LINK_LIBS raven_sim opencv_imgcodecs nlohmann_json::nlohmann_json
)
add_dependencies(raven_register_cli_test raven)
