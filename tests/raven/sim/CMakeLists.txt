raven_add_test(raven_sim_test
  SRCS
    sign_drawing_test.cc
    optics_test.cc
    renderer_test.cc
    crosshair_test.cc
    sgbm_test.cc
    cli_test.cc
  LINK_LIBS raven_sim opencv_calib3d
)
# The CLI tests run the built program.
add_dependencies(raven_sim_test raven)
