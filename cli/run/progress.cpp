#include "run/progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace flotsam::cli {

namespace {

constexpr int kBarWidth = 30;

std::string clockText(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = long(std::min(seconds, 359999.0) + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

}  // namespace

ProgressBar::ProgressBar(double duration, bool enabled)
    : m_duration(duration > 0 ? duration : 1),
      m_enabled(enabled),
      m_start(Clock::now()),
      m_lastDraw(m_start) {}

ProgressBar::~ProgressBar() { finish(); }

bool ProgressBar::stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

void ProgressBar::update(double simulatedTime, std::uint64_t steps) {
  m_time = simulatedTime;
  m_steps = steps;
  if (!m_enabled) return;
  const auto now = Clock::now();
  if (m_drawn && std::chrono::duration<double>(now - m_lastDraw).count() < 1 / kRedrawsPerSecond)
    return;
  m_lastDraw = now;
  draw();
}

void ProgressBar::finish() {
  if (!m_enabled) return;
  draw();
  std::fputc('\n', stderr);
  std::fflush(stderr);
  m_enabled = false;
}

void ProgressBar::draw() {
  const double fraction = std::clamp(m_time / m_duration, 0.0, 1.0);
  const double wall = std::chrono::duration<double>(Clock::now() - m_start).count();
  const double stepsPerSecond = wall > 0 ? double(m_steps) / wall : 0;
  const double eta = fraction > 0 ? wall * (1 - fraction) / fraction : -1;
  const int filled = int(fraction * kBarWidth);
  std::string bar(std::size_t(filled), '#');
  bar.resize(kBarWidth, '.');
  char line[160];
  std::snprintf(line, sizeof line, "\r[%s] %3d%%  t %.3g/%.3g s  %.0f steps/s  ETA %s   ",
                bar.c_str(), int(fraction * 100), m_time, m_duration, stepsPerSecond,
                clockText(eta).c_str());
  std::fputs(line, stderr);
  std::fflush(stderr);
  m_drawn = true;
}

}  // namespace flotsam::cli
