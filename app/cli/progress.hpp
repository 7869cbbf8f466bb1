#pragma once
// Progress of long commands on stderr: the stage, its percent and the estimated time left, from the
// stage reports of the core's loops (sphx/cancel.hpp) and a plan of estimated stage times
// (sphx/progress.hpp). On a terminal one line is rewritten at most 4 times a second and cleared at the
// end; otherwise (a log, a pipe) a plain line appears once the work has run a second, then every 10 s.
// Quiet, it prints nothing at all.
#include <atomic>
#include <chrono>
#include <functional>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/cost.hpp"
#include "sphx/progress.hpp"
#include "workbench.hpp"

namespace sphx::cli {

class ProgressMeter {
 public:
  // `command` prefixes every line ("sphx sweep"); `out` is stderr but for tests.
  ProgressMeter(std::string command, bool quiet, std::FILE* out = stderr);
  ~ProgressMeter();  // finish(false)
  ProgressMeter(const ProgressMeter&) = delete;
  ProgressMeter& operator=(const ProgressMeter&) = delete;

  // The stages to come and their estimated seconds; the clock of the time left starts here.
  void plan(std::vector<PlannedStage> stages);
  // A sink for the core: thread-safe, and it returns at once when a line is not due.
  ProgressSink sink();
  // Put before the stage in every line ("fig03.png", "run 2 of 5"); empty for none.
  void setContext(std::string context);
  // One line of its own (the cost estimate), unless quiet.
  void note(const std::string& line);
  // Clears the terminal line; after plain lines and a success, says how long the work took.
  void finish(bool success = true);
  bool quiet() const noexcept { return m_quiet; }

 private:
  void update(std::string_view stage, double fraction);
  double now() const;
  std::string m_command, m_context;
  bool m_quiet, m_tty;
  std::FILE* m_out;
  std::mutex m_mutex;
  ProgressTracker m_tracker;
  std::chrono::steady_clock::time_point m_start;
  double m_lastLine = -1.0;  // when the last line was printed (s since start), −1 for never
  bool m_lineOpen = false;   // a terminal line to clear
  bool m_printed = false;
  bool m_finished = false;
  // The fast path of a sink call that prints nothing: same stage as before and no line due.
  std::atomic<const char*> m_lastStage{nullptr};
  std::atomic<double> m_nextDue{0.0};
};

// A workbench control that reports to `meter`: its plan and estimate line when the work starts (the
// line for work estimated above kLongWorkSeconds), and `limit()` (asked at every check, so memory
// taken meanwhile counts) for the memory refusal.
scenes::Control meterControl(ProgressMeter& meter, std::function<MemoryLimit()> limit, CancelCheck cancelled = {});

}  // namespace sphx::cli
