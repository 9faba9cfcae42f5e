cmake_minimum_required(VERSION 3.22)
project(RavenVision VERSION 0.1.0 LANGUAGES CXX)

# RavenVision: realtime colour stereo vision after Formwalt (2000),
# "Realtime Color Stereovision Processing". See README.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RAVEN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RAVEN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RAVEN_BUILD_BENCH "Build the Google Benchmark target" ON)

include(cmake/RavenTargets.cmake)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d highgui)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(RAVEN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# The library, one target per stage of the thesis pipeline (Figure 3.1).
add_subdirectory(src/raven/core)
add_subdirectory(src/raven/io)
add_subdirectory(src/raven/band)
add_subdirectory(src/raven/preprocess)
add_subdirectory(src/raven/features)
add_subdirectory(src/raven/cluster)
add_subdirectory(src/raven/source)
add_subdirectory(src/raven/match)
add_subdirectory(src/raven/range)
add_subdirectory(src/raven/view)
add_subdirectory(src/raven/pipeline)
add_subdirectory(src/raven/live)
add_subdirectory(src/raven/stopgo)
add_subdirectory(src/raven/sim)
add_subdirectory(src/raven/eval)
add_subdirectory(src/raven/calibration)
add_subdirectory(src/raven/recognition)
add_subdirectory(src/raven/dense)

# The CLI: a thin layer over the library.
add_subdirectory(apps/raven)

# Fuzz targets (issue 10): a library the tests replay; libFuzzer programs with RAVEN_FUZZ.
add_subdirectory(fuzz)

if(RAVEN_BUILD_BENCH AND NOT RAVEN_SANITIZE)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(RAVEN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
