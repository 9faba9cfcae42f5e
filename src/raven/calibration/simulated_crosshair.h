// The cross-hair calibration (thesis 4.5) of a simulated rig, as a real rig
// is calibrated before it drives: the cross-hair set-up (60 targets at
// 1.5-3 m) rendered through the drive's own cameras - image size, rated and
// true view angles, lens distortion, misalignment, sensor effects - with
// its own sensor noise, and the view-angle models fitted to it
// (CalibrateCrosshair). What `raven demo` ranges its drive with, and the
// benchmark's calibrated rig.
//
// Library target raven_calibration_sim (raven_calibration + raven_sim).
#pragma once

#include <string>

#include "raven/calibration/crosshair_calibration.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::calibration {

// The set-up seen through `drive`'s cameras: scene kCrosshair, 60 frames,
// scenario name "crosshair", seed drive.seed + 1 (noise of its own).
sim::SimulationOptions CrosshairSetupFor(const sim::SimulationOptions& drive);

// Renders CrosshairSetupFor(drive) into the sequence folder `dir`
// (replaced when it exists), reads its targets and calibrates. Throws
// std::runtime_error when fewer than two targets are usable, and what
// Simulate and ReadCrosshairSequence throw.
CrosshairCalibrationResult CalibrateSimulatedRig(const sim::SimulationOptions& drive, const std::string& dir,
                                                 const CrosshairCalibrationOptions& options = {},
                                                 const sim::ProgressCallback& progress = {});

}  // namespace raven::calibration
