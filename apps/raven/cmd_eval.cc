#include "commands.h"

namespace raven::cli {
// Placeholder until the evaluator lands.
Command AddEvalCommand(CLI::App& root) {
  Command c;
  c.app = root.add_subcommand("eval", "Score detections against truth (not yet built)");
  c.run = [] { return 1; };
  return c;
}
}  // namespace raven::cli
