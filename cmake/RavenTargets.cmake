# Helpers that give every RavenVision target the same warnings and sanitizer
# flags, so that the build itself enforces the layering of the stages.

set(RAVEN_WARNINGS -Wall -Wextra -Wpedantic)
set(RAVEN_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)

# Issue 10: libFuzzer builds (clang only; scripts/fuzz.sh, build-fuzz) and
# ThreadSanitizer builds of the threaded tests (scripts/test.sh, build-tsan).
option(RAVEN_FUZZ "Build the libFuzzer targets of fuzz/ (clang; instruments every library)" OFF)
option(RAVEN_SANITIZE_THREAD "Build with ThreadSanitizer (the threaded tests)" OFF)
set(RAVEN_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)
set(RAVEN_TSAN_FLAGS -fsanitize=thread -fno-omit-frame-pointer -g)

function(raven_apply_flags target)
  target_compile_options(${target} PRIVATE ${RAVEN_WARNINGS})
  if(RAVEN_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link ${RAVEN_FUZZ_FLAGS})
    target_link_options(${target} PRIVATE ${RAVEN_FUZZ_FLAGS})
  endif()
  if(RAVEN_SANITIZE_THREAD)
    target_compile_options(${target} PRIVATE ${RAVEN_TSAN_FLAGS})
    target_link_options(${target} PRIVATE ${RAVEN_TSAN_FLAGS})
  endif()
  if(RAVEN_SANITIZE)
    target_compile_options(${target} PRIVATE ${RAVEN_SANITIZER_FLAGS})
    target_link_options(${target} PRIVATE ${RAVEN_SANITIZER_FLAGS})
  endif()
endfunction()

# raven_add_library(NAME SRCS a.cc b.cc PUBLIC_LINK_LIBS x y PRIVATE_LINK_LIBS z)
function(raven_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;PUBLIC_LINK_LIBS;PRIVATE_LINK_LIBS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LINK_LIBS} PRIVATE ${ARG_PRIVATE_LINK_LIBS})
  raven_apply_flags(${name})
endfunction()

# raven_add_test(NAME SRCS a_test.cc LINK_LIBS raven_core)
function(raven_add_test name)
  cmake_parse_arguments(ARG "" "" "SRCS;LINK_LIBS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE ${ARG_LINK_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE RAVEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             RAVEN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  raven_apply_flags(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
