// The plots of `raven eval`, drawn by gnuplot (pngcairo terminal) in a
// subprocess: per target, confidence in detection against normalized
// distance like the thesis's Figures 4.7-4.9, and each relative error (x, y,
// z, width, height) against normalized distance with the confidence overlaid
// on a second y axis like Figures 4.21-4.30. As in the thesis, distance
// decreases to the right (the x axis is reversed), which is the order of time
// on an approach. Two pipelines share the same axes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "raven/eval/evaluate.h"

namespace raven::eval {

struct PlotOptions {
  // gnuplot executable: a name looked up on PATH, or a path. Debian package
  // gnuplot (or gnuplot-nox); the pngcairo terminal is needed.
  std::string gnuplot = "gnuplot";
  int width_px = 800;   // PNG size; 800x560 reads well in a browser and on paper
  int height_px = 560;
  // gnuplot is killed after this many seconds: a whole drive takes well under
  // a second, so anything this long is a hung process, never slow work.
  double timeout_s = 120;

  // Empty when usable; otherwise a message naming the bad field.
  std::string Check() const;
};

// One PNG written, path relative to the output folder.
struct PlotFile {
  std::string file;       // e.g. "confidence_stop-1.png"
  std::string target_id;  // the truth id it shows
  std::string kind;       // "confidence" or an ErrorKindName: "x", "y", "z", "width", "height"
  std::string title;      // the caption shown in report.html
};

struct PlotResult {
  bool gnuplot_found = false;   // false: nothing was drawn (gnuplot is not installed)
  std::vector<PlotFile> files;  // the PNGs written, in report order
};

// Full path of an executable: name itself when it contains a '/', else the
// first match on $PATH. Empty when there is none.
std::string FindExecutable(const std::string& name);

// A folder (parent/prefix.PID.N) removed with everything in it when it goes
// out of scope: the scratch space of a plot run. Throws std::runtime_error
// when it cannot be created.
class ScratchDir {
 public:
  ScratchDir(const std::filesystem::path& parent, const std::string& prefix);
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A gnuplot single-quoted string: everything literal except '' for ' (line
// breaks become spaces).
std::string GnuplotQuote(const std::string& s);

// Runs gnuplot (executable: a path, e.g. FindExecutable's result) on script
// with stdin from /dev/null and stdout + stderr to log; kills it after
// timeout_s. Throws std::runtime_error when it cannot be started, times out,
// or exits non-zero (with its first error line from log). The runner of
// WritePlots, public so that other stages' plots (recognition's threshold
// characteristics) use the same one.
void RunGnuplotScript(const std::string& executable, const std::filesystem::path& script,
                      const std::filesystem::path& log, double timeout_s);

// Draws every plot into out_dir (which must exist). The gnuplot data and
// script go to a temporary folder inside out_dir (removed afterwards); the
// PNGs are rendered there and renamed into out_dir, so a PNG in out_dir is
// always complete. Targets with no defined normalized distance (zero true
// size) get no plot. Returns gnuplot_found = false, and writes nothing, when
// the gnuplot executable is not found. Throws std::runtime_error when gnuplot
// fails (with its first error line), times out, or a file cannot be
// written; std::invalid_argument when pipelines is empty or options.Check()
// fails.
PlotResult WritePlots(const std::vector<PipelineReport>& pipelines,
                      const std::filesystem::path& out_dir, const PlotOptions& options = {});

}  // namespace raven::eval
