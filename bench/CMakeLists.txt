# raven_bench: Google Benchmark timings of the pipeline's stages (one binary;
# each stage adds its *_bench.cc here). Run: build/raven_bench
add_executable(raven_bench
  cluster_bench.cc
  dense_bench.cc
  features_bench.cc
  live_bench.cc
  pipeline_bench.cc
  preprocess_bench.cc
  recognition_bench.cc
  sim_bench.cc
  stopgo_bench.cc
)
target_link_libraries(raven_bench PRIVATE raven_pipeline raven_sim raven_features raven_cluster raven_preprocess raven_stopgo opencv_imgproc opencv_video opencv_calib3d benchmark::benchmark benchmark::benchmark_main)
target_link_libraries(raven_bench PRIVATE raven_dense raven_calibration_sim)
target_link_libraries(raven_bench PRIVATE raven_live)
target_link_libraries(raven_bench PRIVATE raven_recognition raven_recognition_eval)
set_target_properties(raven_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
raven_apply_flags(raven_bench)
