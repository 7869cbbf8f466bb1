#pragma once
// Cancelling and following long work from another thread. The long loops (the neighbourhoods, the
// density and pressure tables, the curves and optima, the whole-field passes) poll a WorkControl once
// per iteration: when its check says yes they skip the rest of their iterations and throw Cancelled,
// and nothing half-computed is kept; its progress sink hears how far the loop has come.
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <string_view>
#include <utility>

namespace sphx {

struct Cancelled : std::exception {
  const char* what() const noexcept override { return "cancelled"; }
};

using CancelCheck = std::function<bool()>;
// Called with a stage's name and the fraction of its iterations begun (0 … 1; 1 once it has ended),
// from any thread of the loop but never from two at once. It must return quickly: it runs inside the
// loop (a sink that prints throttles itself, ProgressMeter).
using ProgressSink = std::function<void(std::string_view stage, double fraction)>;

struct WorkControl {
  CancelCheck cancelled;
  ProgressSink progress;
  WorkControl() = default;
  WorkControl(CancelCheck check) : cancelled(std::move(check)) {}  // NOLINT: a bare check is a control
  WorkControl(CancelCheck check, ProgressSink sink) : cancelled(std::move(check)), progress(std::move(sink)) {}
  // A check that throws counts as a request to cancel; a sink that throws is ignored (progress is
  // advice): neither may leave an OpenMP region.
  bool cancelRequested() const noexcept {
    try {
      return cancelled && cancelled();
    } catch (...) {
      return true;
    }
  }
  void report(std::string_view stage, double fraction) const noexcept {
    try {
      if (progress) progress(stage, fraction);
    } catch (...) {
    }
  }
};

// Exceptions cannot leave an OpenMP region (the runtime would abort): a loop body runs inside
// capture(), which keeps the first exception and stops the loop; rethrow() after the region.
class LoopErrors {
 public:
  template <class F>
  void capture(F&& body) {
    if (m_failed.load(std::memory_order_relaxed)) return;
    try {
      body();
    } catch (...) {
      if (!m_failed.exchange(true)) m_error = std::current_exception();
    }
  }
  bool failed() const { return m_failed.load(std::memory_order_relaxed); }
  void rethrow() const {
    if (m_error) std::rethrow_exception(m_error);
  }

 private:
  std::atomic<bool> m_failed{false};
  std::exception_ptr m_error;
};

// One loop's view of a WorkControl: stop() (or run(body)) begins an iteration and may be called from
// every thread of an OpenMP team. The sink hears at most about 2000 fractions per stage, the first once the loop has
// begun (so polls made ahead of their loops stay silent until then), and 1 from finish(); the cost per
// iteration is one relaxed atomic increment and the check.
class CancelPoll {
 public:
  CancelPoll(const WorkControl& control, std::string_view stage, std::size_t total)
      : m_control(control), m_stage(stage), m_total(total == 0 ? 1 : total),
        m_stride((m_total + 2047) / 2048) {}
  bool stop() noexcept {
    if (m_stop.load(std::memory_order_relaxed)) return true;
    if (m_control.cancelRequested()) m_stop.store(true, std::memory_order_relaxed);
    advance(1);
    return m_stop.load(std::memory_order_relaxed);
  }
  // `units` iterations that will not run counted as done (a probe whose curve ended early).
  void advance(std::size_t units) noexcept {
    const std::size_t before = m_done.fetch_add(units, std::memory_order_relaxed);
    if (m_control.progress && (before + units) / m_stride != before / m_stride &&
        !m_busy.test_and_set(std::memory_order_acquire)) {
      // The count as it is now, and never below what was reported: threads reach here out of order.
      const std::size_t done = m_done.load(std::memory_order_relaxed);
      if (done > m_reported) {
        m_reported = done;
        const double f = static_cast<double>(done) / static_cast<double>(m_total);
        m_control.report(m_stage, f < 1.0 ? f : 1.0);
      }
      m_busy.clear(std::memory_order_release);
    }
  }
  // One iteration's body: skipped once the loop is stopped or an iteration has failed; the first
  // exception a body throws is kept and rethrown by finish() (LoopErrors).
  template <class F>
  void run(F&& body) {
    if (stop() || m_errors.failed()) return;
    m_errors.capture(std::forward<F>(body));
  }
  // The same for a loop of the stage that does not count as its progress.
  template <class F>
  void capture(F&& body) {
    m_errors.capture(std::forward<F>(body));
  }
  // Between the phases of a loop (outside any parallel region): rethrows what an iteration threw, or throws
  // Cancelled if cancelling was asked for.
  void check() {
    m_errors.rethrow();
    if (m_stop.load() || m_control.cancelRequested()) {
      m_stop.store(true);
      throw Cancelled();
    }
  }
  // Rethrows what an iteration threw, throws Cancelled if the loop was stopped, else tells the sink
  // the stage has ended.
  void finish() const {
    m_errors.rethrow();
    if (m_stop.load()) throw Cancelled();
    m_control.report(m_stage, 1.0);
  }

 private:
  const WorkControl& m_control;
  std::string_view m_stage;
  std::size_t m_total, m_stride;
  std::atomic<std::size_t> m_done{0};
  std::size_t m_reported = 0;  // guarded by m_busy
  std::atomic<bool> m_stop{false};
  std::atomic_flag m_busy = ATOMIC_FLAG_INIT;
  LoopErrors m_errors;
};

}  // namespace sphx
