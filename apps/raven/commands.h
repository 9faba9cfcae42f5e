// The raven CLI's subcommands. Each Add*Command registers a CLI11
// subcommand on the root app and returns the function that runs it once the
// command line has been parsed. The CLI is a thin layer over libraven: the
// functions parse flags, call the library and print; exceptions escape to
// main(), which turns them into one line on stderr and exit status 1.
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace raven::cli {

struct Command {
  CLI::App* app = nullptr;     // the subcommand, owned by the root app
  std::function<int()> run;    // returns the exit status
};

// raven simulate --scenario NAME --out DIR ...   (apps/raven/cmd_simulate.cc)
Command AddSimulateCommand(CLI::App& root);
// raven run --sequence DIR | --left SRC --right SRC --rig RIG ...   (cmd_run.cc)
Command AddRunCommand(CLI::App& root);
// raven demo [--out OUT] [--scenario NAME] [--frames N]: simulate + run + eval   (cmd_demo.cc)
Command AddDemoCommand(CLI::App& root);
// raven eval --truth T --detections D [--detections D2] --out REPORT_DIR   (cmd_eval.cc)
Command AddEvalCommand(CLI::App& root);
// raven register --left L --right R: registration estimate for one pair   (cmd_register.cc)
Command AddRegisterCommand(CLI::App& root);
// raven calibrate crosshair | chessboard | report   (cmd_calibrate.cc)
Command AddCalibrateCommand(CLI::App& root);
// raven library build --images DIR --out LIB | views | eval   (cmd_library.cc)
Command AddLibraryCommand(CLI::App& root);
// raven recognize --library LIB IMAGE...   (cmd_recognize.cc)
Command AddRecognizeCommand(CLI::App& root);
// raven disparity --left L --right R --max-disparity N --out D.pfm ...   (cmd_disparity.cc)
Command AddDisparityCommand(CLI::App& root);
// raven view: play a sequence (and its detections) in the live window.
Command AddViewCommand(CLI::App& root);

}  // namespace raven::cli
