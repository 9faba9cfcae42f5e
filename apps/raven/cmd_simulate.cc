#include "commands.h"

namespace raven::cli {
// Placeholder until the simulator lands.
Command AddSimulateCommand(CLI::App& root) {
  Command c;
  c.app = root.add_subcommand("simulate", "Render a synthetic stereo drive (not yet built)");
  c.run = [] { return 1; };
  return c;
}
}  // namespace raven::cli
