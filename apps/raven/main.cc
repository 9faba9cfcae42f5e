// raven: the RavenVision command-line program (CONTRACT.md "Build and binary").
// Exit status: 0 success, 2 bad usage, 1 any other failure with one line on
// stderr naming the file, frame or field at fault.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "RavenVision: realtime colour stereo vision (after Formwalt, 'Realtime Color Stereovision\n"
      "Processing', AFIT 2000). Finds the objects in front of a vehicle from two cameras, tells\n"
      "how far away and how big each one is, and recognises road signs.\n\n"
      "Frame: origin at the right camera's optical centre, x right, y up, z forward, metres.\n"
      "Boxes are [x, y, w, h] in right-image pixels. Run 'raven SUBCOMMAND --help' for details.",
      "raven"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "raven 0.1.0");
  app.footer("Exit status: 0 success, 1 failure (one line on stderr), 2 bad usage.");

  std::vector<raven::cli::Command> commands;
  commands.push_back(raven::cli::AddRunCommand(app));
  commands.push_back(raven::cli::AddDemoCommand(app));
  commands.push_back(raven::cli::AddSimulateCommand(app));
  commands.push_back(raven::cli::AddEvalCommand(app));
  commands.push_back(raven::cli::AddRegisterCommand(app));
  commands.push_back(raven::cli::AddCalibrateCommand(app));
  commands.push_back(raven::cli::AddLibraryCommand(app));
  commands.push_back(raven::cli::AddRecognizeCommand(app));
  commands.push_back(raven::cli::AddDisparityCommand(app));
  commands.push_back(raven::cli::AddViewCommand(app));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Usage errors: one line, exit 2 (CONTRACT).
    if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {
      // CLI11 reports "A subcommand is required" for a misspelt one: name it.
      bool known = false;
      for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
        known = known || sub->get_name() == argv[1];
      if (!known) {
        std::cerr << "raven: unknown subcommand '" << argv[1] << "' (see 'raven --help')\n";
        return 2;
      }
    }
    std::cerr << "raven: " << e.what() << " (see 'raven --help')\n";
    return 2;
  }

  for (const auto& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      return command.run();
    } catch (const CLI::Error& e) {
      // A usage problem only found after parsing (e.g. a required choice
      // between flag groups): still a usage error, exit 2.
      std::cerr << "raven " << command.app->get_name() << ": " << e.what() << " (see 'raven "
                << command.app->get_name() << " --help')\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "raven " << command.app->get_name() << ": " << e.what() << "\n";
      return 1;
    } catch (...) {
      std::cerr << "raven " << command.app->get_name() << ": unknown error\n";
      return 1;
    }
  }
  return 2;
}
