# raven_source: stereo capture, the first stage of the pipeline (thesis
# Figure 3.1 step 1, section 3.3): image folders, sequence folders, video
# files and cameras behind one StereoSource interface, with the
# supplementary grayscale images.
raven_add_library(raven_source
  SRCS
    frame_grabber.cc
    image_folder_source.cc
    image_file.cc
    image_header.cc
    source_internal.cc
    stereo_source.cc
  PUBLIC_LINK_LIBS
    raven_io opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
)
