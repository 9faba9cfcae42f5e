# build/raven: one program, git-style subcommands (CONTRACT.md).
add_executable(raven
  main.cc
  cmd_run.cc
  cmd_demo.cc
  cmd_simulate.cc
  cmd_eval.cc
  cmd_register.cc
  cmd_calibrate.cc
  cmd_library.cc
  cmd_recognize.cc
  cmd_disparity.cc
  cmd_view.cc
)
target_link_libraries(raven PRIVATE raven_io raven_eval raven_sim raven_pipeline raven_stopgo CLI11::CLI11 Threads::Threads)
target_link_libraries(raven PRIVATE raven_recognition raven_recognition_eval raven_recognition_label)
target_link_libraries(raven PRIVATE raven_calibration raven_calibration_sim)
target_link_libraries(raven PRIVATE raven_dense)
target_link_libraries(raven PRIVATE raven_live)
set_target_properties(raven PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
raven_apply_flags(raven)
