#pragma once
/// @file progress.h
/// A one-line progress bar on stderr: simulated time against the duration,
/// steps per wall second and the time left, redrawn in place with '\r' at
/// most kRedrawsPerSecond times a second.

#include <chrono>
#include <cstdint>

namespace flotsam::cli {

/// Draws the progress of a run on stderr.
class ProgressBar {
 public:
  /// Redraws per wall second, at most.
  static constexpr double kRedrawsPerSecond = 10;

  /// A bar for a run of `duration` simulated seconds (> 0). Draws nothing
  /// unless `enabled` (pass `stderrIsTerminal()` and the user's choice).
  ProgressBar(double duration, bool enabled);
  /// Ends the line if it was drawn.
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Reports the simulated time (s) and the steps taken; redraws when the
  /// last redraw is old enough.
  void update(double simulatedTime, std::uint64_t steps);
  /// Draws the last state and ends the line (once; later calls do nothing).
  void finish();

  /// Whether stderr is a terminal (a bar in a log file is only noise).
  [[nodiscard]] static bool stderrIsTerminal();

 private:
  void draw();

  using Clock = std::chrono::steady_clock;
  double m_duration;
  bool m_enabled;
  bool m_drawn = false;
  double m_time = 0;
  std::uint64_t m_steps = 0;
  Clock::time_point m_start;
  Clock::time_point m_lastDraw;
};

}  // namespace flotsam::cli
