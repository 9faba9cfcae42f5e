# raven_dense: dense disparity by census + semi-global matching (issue 9),
# its outputs (PFM, colour map, depth, point cloud) and its evaluation
# against ground truth (bad-N, KITTI D1).
raven_add_library(raven_dense
  SRCS
    census.cc
    dense_matcher.cc
    dense_metrics.cc
    dense_options.cc
    dense_outputs.cc
    disparity_select.cc
    hole_fill.cc
    pfm.cc
    pyramid.cc
    sgm.cc
    worker_pool.cc
  PUBLIC_LINK_LIBS
    raven_core raven_io raven_source opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d Threads::Threads
)
# The kernels' plain loops instead of OpenCV's universal intrinsics
# (simd_util.h): for machines without 128-bit SIMD, and to run the bit-exact
# tests against the scalar fallback (-DRAVEN_DENSE_NO_SIMD=ON).
option(RAVEN_DENSE_NO_SIMD "Build raven_dense's kernels without SIMD" OFF)
if(RAVEN_DENSE_NO_SIMD)
  target_compile_definitions(raven_dense PRIVATE RAVEN_DENSE_NO_SIMD)
endif()
