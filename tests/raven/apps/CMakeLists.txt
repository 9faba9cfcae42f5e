raven_add_test(raven_cli_test
  SRCS
    raven_cli_test.cc
  LINK_LIBS
    opencv_core nlohmann_json::nlohmann_json
)
add_dependencies(raven_cli_test raven)

raven_add_test(raven_demo_cli_test
  SRCS
    demo_cli_test.cc
  LINK_LIBS
    raven_io
)
add_dependencies(raven_demo_cli_test raven)
