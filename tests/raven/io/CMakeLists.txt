raven_add_test(raven_io_test
  SRCS
    atomic_file_test.cc
    records_test.cc
    rig_file_test.cc
  LINK_LIBS raven_io
)
