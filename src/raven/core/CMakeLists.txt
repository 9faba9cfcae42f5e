# raven_core: image types, the rig model and the stereo geometry (thesis 3.7).
raven_add_library(raven_core
  SRCS
    rig.cc
    supplementary_gray.cc
    view_angle_model.cc
    stereo_geometry.cc
  PUBLIC_LINK_LIBS
    opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen
)
