#pragma once
// How far long work has come and how long it has left, from the stage reports of its loops
// (sphx/cancel.hpp) and a plan of the stages it will run with their estimated times (sphx/cost.hpp).
// The time left is the plan's remaining estimate scaled by how the run so far compares with its own
// estimate, so a machine slower or faster than the reference corrects itself as the run goes on.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace sphx {

struct PlannedStage {
  std::string name;
  double seconds = 0.0;
};

class ProgressTracker {
 public:
  ProgressTracker() = default;
  explicit ProgressTracker(std::vector<PlannedStage> plan);
  // A report of `stage` at `fraction` (0 … 1), `elapsed` seconds after the work began. A stage found
  // later in the plan ends every stage before it (stages that were cached never report); a stage not in
  // the plan is followed by its own rate alone; a stage that reports again after it reached 1 is its
  // next entry in the plan (a repetition).
  void update(std::string_view stage, double fraction, double elapsed);
  const std::string& stage() const noexcept { return m_stage; }
  double stageFraction() const noexcept { return m_stageFraction; }
  // The current stage is in the plan (else fraction() and secondsLeft() know only that stage).
  bool planned() const noexcept { return m_cur != npos; }
  // The fraction of the plan's estimated time that is done (the stage's own fraction without a plan).
  double fraction() const noexcept;
  // Estimated seconds left; NaN until the first fraction above 0.
  double secondsLeft() const noexcept;

 private:
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::vector<PlannedStage> m_plan;
  std::size_t m_passed = 0;   // plan entries before this index have ended
  std::size_t m_cur = npos;   // the plan entry running, npos for a stage not in the plan
  std::string m_stage;
  double m_stageFraction = 0.0, m_elapsed = 0.0, m_stageStart = 0.0;
  std::size_t find(std::string_view stage, std::size_t from) const noexcept;
  double plannedDone() const noexcept;   // estimated seconds of what has been done
  double plannedTotal() const noexcept;
};

}  // namespace sphx
