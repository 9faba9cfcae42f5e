// raven_make_sign_library: generates the default object library at build
// time (CMake target raven_sign_library -> build/signs.ravenlib) from the
// simulator's drawings of the five thesis signs, rendered as the raven
// camera sees them (sign_views.h with SignViewSetOptions' defaults), the
// same views `raven library views` writes as PNGs.
//
//   raven_make_sign_library --out FILE [--camera raven|hd]
//
// --camera hd renders the views through the simulator's hd camera
// (sign_views.h SignCameraByName) instead: build/signs-hd.ravenlib.
//
// Exit status 0, or 1 with one line on stderr.
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "raven/recognition/library_file.h"
#include "raven/recognition/object_library.h"
#include "raven/recognition/sign_views.h"

int main(int argc, char** argv) {
  std::string out, camera = "raven";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
    } else if (std::strcmp(argv[i], "--camera") == 0 && i + 1 < argc) {
      camera = argv[++i];
    } else {
      std::cerr << "usage: raven_make_sign_library --out FILE [--camera raven|hd]\n";
      return 2;
    }
  }
  if (out.empty() || !raven::recognition::SignCameraByName(camera)) {
    std::cerr << "usage: raven_make_sign_library --out FILE [--camera raven|hd]\n";
    return 2;
  }
  try {
    using namespace raven::recognition;
    const auto views = RenderSignViewSet(SignViewSetOptions{}, *SignCameraByName(camera));
    const ObjectLibrary library = BuildLibrary(AsLabelledImages(views), LibraryBuildOptions{});
    WriteLibraryFile(out, library);
  } catch (const std::exception& e) {
    std::cerr << "raven_make_sign_library: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
