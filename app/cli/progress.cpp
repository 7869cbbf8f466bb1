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
  m_lastStage.store(nullptr);
  m_nextDue.store(0.0);
}

void ProgressMeter::setContext(std::string context) {
  const std::lock_guard<std::mutex> lock(m_mutex);
  m_context = std::move(context);
}

ProgressSink ProgressMeter::sink() {
  if (m_quiet) return {};
  return [this](std::string_view stage, double fraction) { update(stage, fraction); };
}

void ProgressMeter::update(std::string_view stage, double fraction) {
  // Within a stage the tracker needs only the latest fraction, when a line is due: every other call
  // returns here, without the lock.
  const double t0 = now();
  // A stage's end (1) always reaches the tracker: it tells a repetition from a late report.
  if (fraction < 1.0 && stage.data() == m_lastStage.load(std::memory_order_relaxed) &&
      t0 < m_nextDue.load(std::memory_order_relaxed))
    return;
  const std::lock_guard<std::mutex> lock(m_mutex);
  const double t = now();
  m_tracker.update(stage, fraction, t);
  m_lastStage.store(stage.data(), std::memory_order_relaxed);
  const bool due = m_tty ? (m_lastLine < 0.0 || t - m_lastLine >= kTerminalInterval)
                         : (m_lastLine < 0.0 ? t >= kFirstPlainLine : t - m_lastLine >= kPlainInterval);
  if (!due || m_finished) {
    const double next = m_lastLine < 0.0 ? (m_tty ? t : kFirstPlainLine) : m_lastLine + (m_tty ? kTerminalInterval : kPlainInterval);
    m_nextDue.store(next, std::memory_order_relaxed);
    return;
  }
  m_lastLine = t;
  m_nextDue.store(t + (m_tty ? kTerminalInterval : kPlainInterval), std::memory_order_relaxed);
  const double left = m_tracker.secondsLeft();
  const auto percent = [](double f) { return std::to_string(static_cast<int>(std::floor(100.0 * f))) + " %"; };
  std::string line = m_command + ": " + (m_context.empty() ? "" : m_context + ": ") + m_tracker.stage() + " " +
                     percent(m_tracker.stageFraction());
  if (m_tracker.planned()) {
    line += " (all " + percent(m_tracker.fraction()) + ")";
    if (std::isfinite(left)) line += ", about " + formatSeconds(left) + " left";
  } else if (std::isfinite(left)) {
    line += ", about " + formatSeconds(left) + " left in this stage";
  }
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

scenes::Control meterControl(ProgressMeter& meter, std::function<MemoryLimit()> limit, CancelCheck cancelled) {
  scenes::Control c;
  c.cancelled = std::move(cancelled);
  c.progress = meter.sink();
  c.memoryLimit = limit;
  c.started = [&meter, limit](const scenes::WorkEstimate& e) {
    meter.plan(e.plan);
    if (e.seconds > kLongWorkSeconds) {
      const MemoryLimit l = limit();
      meter.note("estimate " + e.text + " (" + formatBytes(l.bytes) + " available: " + l.source + ")");
    }
  };
  return c;
}

}  // namespace sphx::cli
