// libFuzzer entry point: see targets.h (FuzzImageSource).
#include <cstdio>
#include <cstdlib>

#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string violation = raven::fuzz::FuzzImageSource(data, size);
  if (!violation.empty()) {
    std::fprintf(stderr, "FuzzImageSource: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
