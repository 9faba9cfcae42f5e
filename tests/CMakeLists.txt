# The test tree mirrors src/raven/: one folder per stage.
add_subdirectory(raven/core)
add_subdirectory(raven/io)
add_subdirectory(raven/band)
add_subdirectory(raven/source)
add_subdirectory(raven/sim)
add_subdirectory(raven/eval)
add_subdirectory(raven/apps)
