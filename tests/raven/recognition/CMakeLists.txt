# Tests of multiscale nominal-frequency recognition (src/raven/recognition).
raven_add_test(raven_recognition_test
  SRCS
    signature_test.cc
    object_library_test.cc
    library_file_test.cc
    object_recognizer_test.cc
    match_kernels_test.cc
    no_allocation_test.cc
    label_detections_test.cc
    ncc_baseline_test.cc
  LINK_LIBS raven_recognition raven_recognition_eval raven_recognition_label opencv_imgcodecs
)

# The accuracy test reads the default library generated at build time
# (build/signs.ravenlib); the CLI tests run the built program.
raven_add_test(raven_recognition_eval_test
  SRCS
    accuracy_test.cc
    cli_test.cc
  LINK_LIBS raven_recognition raven_recognition_eval nlohmann_json::nlohmann_json
)
add_dependencies(raven_recognition_eval_test raven raven_sign_library)
# The hd library (signs-hd.ravenlib) is generated only outside sanitizer builds.
if(NOT RAVEN_SANITIZE)
  target_compile_definitions(raven_recognition_eval_test PRIVATE RAVEN_HD_SIGN_LIBRARY_BUILT=1)
endif()
