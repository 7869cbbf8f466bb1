#include "sphx/progress.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sphx {

ProgressTracker::ProgressTracker(std::vector<PlannedStage> plan) : m_plan(std::move(plan)) {}

std::size_t ProgressTracker::find(std::string_view stage, std::size_t from) const noexcept {
  for (std::size_t i = from; i < m_plan.size(); ++i)
    if (m_plan[i].name == stage) return i;
  return npos;
}

void ProgressTracker::update(std::string_view stage, double fraction, double elapsed) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  // A repetition of a stage that had ended (the reports of one run never fall: CancelPoll).
  const bool restarted = stage == m_stage && m_stageFraction >= 1.0 && fraction < 1.0;
  if (stage != m_stage || restarted) {
    if (m_cur != npos) m_passed = m_cur + 1;
    m_cur = find(stage, m_passed);
    if (m_cur != npos) m_passed = m_cur;
    m_stage = std::string(stage);
    m_stageStart = elapsed;
  }
  m_stageFraction = fraction;
  m_elapsed = elapsed;
}

double ProgressTracker::plannedDone() const noexcept {
  double s = 0.0;
  for (std::size_t i = 0; i < m_passed && i < m_plan.size(); ++i) s += m_plan[i].seconds;
  if (m_cur != npos) s += m_stageFraction * m_plan[m_cur].seconds;
  return s;
}

double ProgressTracker::plannedTotal() const noexcept {
  double s = 0.0;
  for (const PlannedStage& p : m_plan) s += p.seconds;
  return s;
}

double ProgressTracker::fraction() const noexcept {
  const double total = plannedTotal();
  if (m_cur == npos || !(total > 0.0)) return m_stageFraction;
  return std::clamp(plannedDone() / total, 0.0, 1.0);
}

double ProgressTracker::secondsLeft() const noexcept {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double total = plannedTotal();
  const double done = plannedDone();
  if (m_cur == npos) {
    // The stage's own rate, then whatever the plan still holds.
    const double spent = m_elapsed - m_stageStart;
    const double own = m_stageFraction > 0.0 && spent > 0.0 ? spent * (1.0 - m_stageFraction) / m_stageFraction : kNaN;
    return own + std::max(total - done, 0.0);
  }
  const double left = std::max(total - done, 0.0);
  if (!(done > 0.0) || !(m_elapsed > 0.0)) return left;
  // How this run compares with the estimate so far, trusted in proportion to how much of it is done.
  const double ratio = m_elapsed / done;
  const double trust = std::min(1.0, done / (0.1 * total));
  return left * (trust * ratio + (1.0 - trust));
}

}  // namespace sphx
