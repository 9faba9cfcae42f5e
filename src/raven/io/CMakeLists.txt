# raven_io: rig files, JSON-lines records, atomic outputs.
raven_add_library(raven_io
  SRCS
    atomic_file.cc
    records.cc
    rig_file.cc
  PUBLIC_LINK_LIBS
    raven_core nlohmann_json::nlohmann_json opencv_imgcodecs
)
