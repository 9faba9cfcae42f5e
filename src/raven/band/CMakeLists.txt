# raven_band: colour bands and colour cross optimisation (thesis 3.4, Figure 3.7),
# shared by registration preprocessing and feature group correspondence.
raven_add_library(raven_band
  SRCS
    colour_band.cc
  PUBLIC_LINK_LIBS
    opencv_core
)
# The AVX2 error curve must give the reference's floats bit for bit: GCC
# contracts a multiply and an add into one FMA wherever the target has FMA
# (also in ISO C++ mode), which rounds once instead of twice.
set_source_files_properties(colour_band.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
