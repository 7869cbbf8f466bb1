#pragma once
// Cancelling long work from another thread. The long loops (the density table, the sweep geometry,
// the curves and optima) poll a CancelCheck once per iteration; when it says yes they skip the rest
// of their iterations and throw Cancelled, and nothing half-computed is kept.
#include <atomic>
#include <exception>
#include <functional>

namespace sphx {

struct Cancelled : std::exception {
  const char* what() const noexcept override { return "cancelled"; }
};

using CancelCheck = std::function<bool()>;

// One loop's view of a CancelCheck: stop() may be called from every thread of an OpenMP team.
class CancelPoll {
 public:
  explicit CancelPoll(const CancelCheck& check) : m_check(check) {}
  bool stop() {
    if (m_stop.load(std::memory_order_relaxed)) return true;
    if (m_check && m_check()) m_stop.store(true, std::memory_order_relaxed);
    return m_stop.load(std::memory_order_relaxed);
  }
  void finish() const {
    if (m_stop.load()) throw Cancelled();
  }

 private:
  const CancelCheck& m_check;
  std::atomic<bool> m_stop{false};
};

}  // namespace sphx
