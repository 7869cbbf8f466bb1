#include "progress.hpp"

#include <unistd.h>

#include <cmath>

#include "sphx/cost.hpp"

namespace sphx::cli {

namespace {
constexpr double kTerminalInterval = 0.25;  // s between rewrites of the terminal line
constexpr double kFirstPlainLine = 1.0;     // s before the first plain line
constexpr double kPlainInterval = 10.0;     // s between plain lines
}  // namespace

ProgressMeter::ProgressMeter(std::string command, bool quiet, std::FILE* out)
    : m_command(std::move(command)), m_quiet(quiet), m_tty(::isatty(::fileno(out)) == 1), m_out(out),
      m_start(std::chrono::steady_clock::now()) {}

ProgressMeter::~ProgressMeter() { finish(false); }

double ProgressMeter::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
}

void ProgressMeter::plan(std::vector<PlannedStage> stages) {
  const std::lock_guard<std::mutex> lock(m_mutex);
  m_tracker = ProgressTracker(std::move(stages));
  m_start = std::chrono::steady_clock::now();
  m_lastLine = -1.0;
}

ProgressSink ProgressMeter::sink() {
  if (m_quiet) return {};
  return [this](std::string_view stage, double fraction) { update(stage, fraction); };
}

void ProgressMeter::update(std::string_view stage, double fraction) {
  const std::lock_guard<std::mutex> lock(m_mutex);
  const double t = now();
  m_tracker.update(stage, fraction, t);
  const bool due = m_tty ? (m_lastLine < 0.0 || t - m_lastLine >= kTerminalInterval)
                         : (m_lastLine < 0.0 ? t >= kFirstPlainLine : t - m_lastLine >= kPlainInterval);
  if (!due || m_finished) return;
  m_lastLine = t;
  const double left = m_tracker.secondsLeft();
  std::string line = m_command + ": " + m_tracker.stage() + " " +
                     std::to_string(static_cast<int>(std::floor(100.0 * m_tracker.stageFraction()))) + " %";
  if (m_tracker.fraction() != m_tracker.stageFraction())
    line += " (all " + std::to_string(static_cast<int>(std::floor(100.0 * m_tracker.fraction()))) + " %)";
  if (std::isfinite(left)) line += ", about " + formatSeconds(left) + " left";
  if (m_tty) {
    std::fprintf(m_out, "\r\033[K%s", line.c_str());
    m_lineOpen = true;
  } else {
    std::fprintf(m_out, "%s\n", line.c_str());
  }
  std::fflush(m_out);
  m_printed = true;
}

void ProgressMeter::note(const std::string& line) {
  if (m_quiet) return;
  const std::lock_guard<std::mutex> lock(m_mutex);
  std::fprintf(m_out, "%s%s: %s\n", m_lineOpen ? "\r\033[K" : "", m_command.c_str(), line.c_str());
  m_lineOpen = false;
  std::fflush(m_out);
}

void ProgressMeter::finish(bool success) {
  const std::lock_guard<std::mutex> lock(m_mutex);
  if (m_finished) return;
  m_finished = true;
  if (m_lineOpen) std::fprintf(m_out, "\r\033[K");
  else if (m_printed && !m_tty && success) std::fprintf(m_out, "%s: done in %s\n", m_command.c_str(), formatSeconds(now()).c_str());
  std::fflush(m_out);
}

}  // namespace sphx::cli
