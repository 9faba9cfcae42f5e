#include "raven/calibration/simulated_crosshair.h"

#include <stdexcept>

namespace raven::calibration {

sim::SimulationOptions CrosshairSetupFor(const sim::SimulationOptions& drive) {
  sim::SimulationOptions o = drive;
  o.scenario = "crosshair";
  o.scene = sim::SceneKind::kCrosshair;
  o.frames = 60;
  o.seed = drive.seed + 1;
  return o;
}

CrosshairCalibrationResult CalibrateSimulatedRig(const sim::SimulationOptions& drive, const std::string& dir,
                                                 const CrosshairCalibrationOptions& options,
                                                 const sim::ProgressCallback& progress) {
  sim::SimulateOutputOptions output;
  output.force = true;
  sim::Simulate(CrosshairSetupFor(drive), dir, output, progress);
  const CrosshairSequence targets = ReadCrosshairSequence(dir);
  if (targets.samples.size() < 2)
    throw std::runtime_error(dir + ": only " + std::to_string(targets.samples.size()) +
                             " usable cross-hair targets, cannot calibrate");
  return CalibrateCrosshair(targets.rig, targets.samples, options);
}

}  // namespace raven::calibration
