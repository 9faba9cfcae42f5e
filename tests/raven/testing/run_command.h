// Runs the built raven binary in tests and captures its exit status, stdout
// and stderr (for the CLI contract: exit 0/1/2, one line on stderr).
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "temp_dir.h"

namespace raven::testing {

struct CommandResult {
  int exit_status = -1;  // -1 when killed by a signal
  std::string out, err;
};

inline std::string RavenBinary() { return std::string(RAVEN_BINARY_DIR) + "/raven"; }

inline std::string ReadWhole(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// args are passed through /bin/sh: quote them yourself where needed.
inline CommandResult RunRaven(const std::string& args) {
  TempDir capture;
  const std::string out = capture / "stdout", err = capture / "stderr";
  const std::string command = RavenBinary() + " " + args + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult r;
  if (status != -1 && WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  r.out = ReadWhole(out);
  r.err = ReadWhole(err);
  return r;
}

inline int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s)
    if (c == '\n') ++n;
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

}  // namespace raven::testing
