// Matchers that say what failed for geometry tests (after COLMAP's EigenMatrixNear).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <gmock/gmock.h>

namespace raven::testing {

// |actual - expected| <= tolerance * max(1, |expected|), component-wise.
MATCHER_P2(PointNearRelative, expected, tolerance,
           "is within " + ::testing::PrintToString(tolerance) + " (relative) of " +
               ::testing::PrintToString(Eigen::Vector3d(expected).transpose())) {
  const Eigen::Vector3d e = expected;
  const double scale = std::max(1.0, e.norm());
  const double error = (arg - e).norm() / scale;
  *result_listener << "point (" << arg.transpose() << "), relative error " << error;
  return error <= tolerance;
}

}  // namespace raven::testing
