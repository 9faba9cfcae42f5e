# raven_recognition: multiscale nominal-frequency object recognition (thesis
# 3.8, 4.6): signatures, the object library and its file, coarse-to-fine
# matching. What `raven library build`, `raven recognize` and
# `raven run --library` use.
raven_add_library(raven_recognition
  SRCS
    signature.cc
    object_library.cc
    library_file.cc
    object_recognizer.cc
    match_kernels.cc
  PUBLIC_LINK_LIBS
    raven_io opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
)

# raven_recognition_label: the pipeline's detections labelled with a library
# (`raven run --library LIB`): LabelDetections and the LabellingPipeline
# decorator of any FramePipeline; kept out of raven_recognition so that
# recognising needs no pipeline.
raven_add_library(raven_recognition_label
  SRCS
    label_detections.cc
  PUBLIC_LINK_LIBS
    raven_recognition raven_pipeline
)

# raven_recognition_eval: the thesis 4.6 evaluation on the simulator's signs
# (sign images at 10, 25, 50 m, distractors, threshold curves, the NCC
# baseline) for `raven library eval` and the tests; kept out of
# raven_recognition so that recognising needs no simulator.
raven_add_library(raven_recognition_eval
  SRCS
    sign_views.cc
    ncc_baseline.cc
    recognition_eval.cc
  PUBLIC_LINK_LIBS
    raven_recognition raven_sim raven_eval
)

# The default library: the five signs of thesis 4.6 drawn by the simulator
# (sim/sign_drawing.h), rendered as the raven camera sees them
# (sign_views.h, SignViewSetOptions defaults) and built into
# ${PROJECT_BINARY_DIR}/signs.ravenlib at build time (never committed).
add_executable(raven_make_sign_library tools/make_sign_library.cc)
target_link_libraries(raven_make_sign_library PRIVATE raven_recognition_eval)
raven_apply_flags(raven_make_sign_library)
set(RAVEN_SIGN_LIBRARY ${PROJECT_BINARY_DIR}/signs.ravenlib CACHE INTERNAL
    "The default object library of the five thesis signs, generated at build time")
add_custom_command(
  OUTPUT ${RAVEN_SIGN_LIBRARY}
  COMMAND raven_make_sign_library --out ${RAVEN_SIGN_LIBRARY}
  DEPENDS raven_make_sign_library
  COMMENT "Building the default sign library ${RAVEN_SIGN_LIBRARY}"
  VERBATIM)
# The same five signs seen through the simulator's hd camera (1280x720):
# what the accuracy test holds to the issue's goals (README). Not in
# sanitizer builds: rendering 1280 hd views there takes minutes, and the
# release build checks the goals.
if(NOT RAVEN_SANITIZE)
  set(RAVEN_SIGN_LIBRARY_HD ${PROJECT_BINARY_DIR}/signs-hd.ravenlib CACHE INTERNAL
      "The five thesis signs through the hd camera, generated at build time")
  add_custom_command(
    OUTPUT ${RAVEN_SIGN_LIBRARY_HD}
    COMMAND raven_make_sign_library --out ${RAVEN_SIGN_LIBRARY_HD} --camera hd
    DEPENDS raven_make_sign_library
    COMMENT "Building the hd sign library ${RAVEN_SIGN_LIBRARY_HD}"
    VERBATIM)
  add_custom_target(raven_sign_library ALL DEPENDS ${RAVEN_SIGN_LIBRARY} ${RAVEN_SIGN_LIBRARY_HD})
else()
  add_custom_target(raven_sign_library ALL DEPENDS ${RAVEN_SIGN_LIBRARY})
endif()
