// raven view: playback in the live window — a sequence folder (or two image
// folders / videos / cameras) with, optionally, the detections a `raven run`
// wrote for it, drawn as the HUD of `raven run --show` (thesis 3.2), or in
// calibration mode (4.5). Nothing is processed: boxes come from the file.
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "commands.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/live/live_display.h"
#include "raven/source/stereo_source.h"

namespace raven::cli {
namespace {

struct ViewFlags {
  std::string sequence, left, right, detections, snapshot;
  double rate_fps = 10;
  int64_t max_frames = -1;
  bool calibration_mode = false, paused = false, truth = false, loop = false;
};

}  // namespace

Command AddViewCommand(CLI::App& root) {
  auto flags = std::make_shared<ViewFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "view",
      "Play a stereo sequence in the live window (the heads-up display of raven run --show):\n"
      "the right image with the object windows of a detections file, the top-down map and the\n"
      "frame status; or the calibration view (--calibration-mode). Needs a display (xvfb-run on\n"
      "a headless machine).");
  c.app = app;
  app->footer(live::LiveDisplay::KeyHelp() +
              "\nExample: raven run --sequence seq --out det.jsonl && raven view --sequence seq "
              "--detections det.jsonl");
  auto* sequence = app->add_option("--sequence", flags->sequence,
                                   "Sequence folder DIR (CONTRACT): DIR/left, DIR/right; "
                                   "DIR/truth.jsonl when present is drawn with --truth or key t")
                       ->check(CLI::ExistingDirectory);
  auto* left = app->add_option("--left", flags->left, "Left source: image folder, video file or cam:N");
  auto* right = app->add_option("--right", flags->right, "Right source: same kind as --left");
  sequence->excludes(left)->excludes(right);
  left->needs(right);
  right->needs(left);
  app->add_option("--detections", flags->detections,
                  "Detections JSON-lines file (raven run --out) whose objects are drawn, matched "
                  "to the pairs by frame index")
      ->check(CLI::ExistingFile);
  app->add_option("--rate", flags->rate_fps,
                  "Playback rate, frames per second (default 10, the thesis's capture rate; 0: as "
                  "fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));
  app->add_option("--max-frames", flags->max_frames, "Stop after N frames (default: all)")
      ->check(CLI::PositiveNumber);
  app->add_flag("--calibration-mode", flags->calibration_mode,
                "Both images side by side with the red cross-hairs (thesis 4.5) and the live "
                "registration estimate (shift px, roll deg, row error px)");
  app->add_flag("--truth", flags->truth, "Draw the truth boxes (DIR/truth.jsonl) from the start");
  app->add_flag("--paused", flags->paused, "Start paused (space resumes, n steps)");
  app->add_option("--snapshot", flags->snapshot,
                  "Write the last image shown to this PNG when the playback ends");

  c.run = [=]() -> int {
    const ViewFlags& f = *flags;
    if (f.sequence.empty() && f.left.empty())
      throw CLI::RequiredError("an input (--sequence DIR, or --left SRC --right SRC)");
    SourceOptions source_options;
    if (!f.sequence.empty() && std::filesystem::exists(f.sequence + "/rig.yml")) {
      const Rig rig = ReadRigFile(f.sequence + "/rig.yml");
      source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
    }
    std::unique_ptr<StereoSource> source = f.sequence.empty()
                                               ? OpenStereoSource(f.left, f.right, source_options)
                                               : OpenSequenceFolder(f.sequence, source_options);
    std::unordered_map<int64_t, DetectionFrame> detections;
    if (!f.detections.empty())
      for (DetectionFrame& d : ReadDetectionsFile(f.detections)) detections[d.frame] = std::move(d);
    std::vector<TruthFrame> truth;
    const std::string truth_path = f.sequence.empty() ? "" : f.sequence + "/truth.jsonl";
    if (!truth_path.empty() && std::filesystem::exists(truth_path)) truth = ReadTruthFile(truth_path);

    live::LiveDisplayOptions options;
    options.calibration_mode = f.calibration_mode;
    options.start_paused = f.paused;
    options.final_snapshot_path = f.snapshot;
    options.hud.draw_truth = f.truth;
    options.window_name = "raven view";
    live::LiveDisplay display(options);
    StereoFrame frame;
    int64_t shown = 0;
    const auto period = f.rate_fps > 0 ? std::chrono::duration<double>(1.0 / f.rate_fps)
                                       : std::chrono::duration<double>(0);
    auto next = std::chrono::steady_clock::now();
    while (f.max_frames < 0 || shown < f.max_frames) {
      const ReadResult r = source->Read(frame);
      if (r.status == ReadStatus::kEnd) {
        if (!r.reason.empty()) std::cerr << "raven view: source ended early: " << r.reason << "\n";
        break;
      }
      if (r.status == ReadStatus::kSkipped) {
        std::cerr << "raven view: warning: frame " << r.index << " skipped: " << r.reason << "\n";
        continue;
      }
      live::DisplayInput in;
      in.left = &frame.left;
      in.right = &frame.right;
      in.matched_right = &frame.right;
      const auto d = detections.find(r.index);
      if (d != detections.end()) {
        in.objects = &d->second.objects;
        in.status.latency_ms = d->second.latency_ms;
      }
      if (r.index >= 0 && r.index < static_cast<int64_t>(truth.size()) && truth[r.index].frame == r.index)
        in.truth = &truth[r.index].objects;
      in.status.frame = r.index;
      in.status.source = source->Describe();
      if (!display.Show(in)) break;
      ++shown;
      if (period.count() > 0) {
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        const auto now = std::chrono::steady_clock::now();
        if (next < now) next = now;
        std::this_thread::sleep_until(next);
      }
    }
    display.Close();
    std::cerr << "raven view: " << shown << " frames shown\n";
    return shown > 0 ? 0 : 1;
  };
  return c;
}

}  // namespace raven::cli
