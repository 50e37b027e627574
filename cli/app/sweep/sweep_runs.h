#pragma once
// Private to the flotsam program: a sweep's finished runs read back from
// their folders, and their differences from a reference run or a known
// answer (`flotsam sweep --collect`).

#include "app/sweep/sweep.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::cli {

struct BodyTrack {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p, force, torque;
  std::vector<Eigen::Quaterniond> q;
};

struct FluidTrack {
  std::vector<double> t, kineticEnergy;
  std::vector<Eigen::Matrix<double, 6, 1>> bounds;
};

// One column of one body (or the fluid) over time.
struct Series {
  std::vector<double> t, v;
};

// What one configuration's folder holds.
struct RunData {
  std::string status = "missing";
  std::optional<double> wallSeconds, simulatedSeconds, steps, avgIterations, avgDensityError,
      maxDensityError, fluidParticles, peakRssKb;
  std::map<std::string, BodyTrack> bodies;
  FluidTrack fluid;
  // Every numeric column over time, for --expect and --expect-curve:
  // "NAME.COLUMN" → frame times and values.
  std::map<std::string, Series> series;
};

// Differences from the reference.
struct Diff {
  double sumPos2 = 0, maxPos = 0, sumRot2 = 0, maxRot = 0, sumForce2 = 0, sumTorque2 = 0;
  std::size_t samples = 0;
  [[nodiscard]] double posRms() const { return samples ? std::sqrt(sumPos2 / samples) : 0; }
  [[nodiscard]] double rotRms() const { return samples ? std::sqrt(sumRot2 / samples) : 0; }
  [[nodiscard]] double forceRms() const { return samples ? std::sqrt(sumForce2 / samples) : 0; }
  [[nodiscard]] double torqueRms() const { return samples ? std::sqrt(sumTorque2 / samples) : 0; }
  void add(const Diff& o) {
    sumPos2 += o.sumPos2;
    sumRot2 += o.sumRot2;
    sumForce2 += o.sumForce2;
    sumTorque2 += o.sumTorque2;
    maxPos = std::max(maxPos, o.maxPos);
    maxRot = std::max(maxRot, o.maxRot);
    samples += o.samples;
  }
};

// Against a known curve: the mean and largest |run − curve| over the
// curve's points inside the run's time range, the run interpolated
// linearly between its frames, and how many points that was.
struct CurveDiff {
  double mean = 0, max = 0;
  std::size_t points = 0;
};

/// What the configuration's folder `runDir` holds: its summary, resources and
/// CSV files ("missing" or "invalid" status when they cannot be used).
[[nodiscard]] RunData readRun(const std::filesystem::path& runDir);

/// A body's differences from the reference's, on the run's frame times.
[[nodiscard]] Diff compareBody(const BodyTrack& run, const BodyTrack& ref);

/// Largest difference of the fluid's bounds (m) and RMS of its kinetic energy's (J).
[[nodiscard]] std::pair<double, double> compareFluid(const FluidTrack& run, const FluidTrack& ref);

/// The value an --expect compares: the last frame's, or the mean over the
/// frames in its window; nullopt when the run has no such frame.
[[nodiscard]] std::optional<double> expectedMeasure(const Series& s, const SweepExpect& e);

/// Against a known curve: the mean and largest |run − curve| over the
/// curve's points inside the run's time range, the run interpolated
/// linearly between its frames, and how many points that was.
[[nodiscard]] CurveDiff compareCurve(const Series& s, const SweepCurve& c);

}  // namespace flotsam::cli
