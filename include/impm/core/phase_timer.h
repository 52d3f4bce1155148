#pragma once

#include <deal.II/base/timer.h>

#include <chrono>
#include <optional>

namespace impm
{
  /**
   * A section of the run's TimerOutput (the per-phase summary at the end of
   * a run) for the lifetime of this object, or nothing when there is no
   * TimerOutput (modules used on their own, as in the tests).
   */
  class PhaseTimer
  {
  public:
    PhaseTimer(dealii::TimerOutput *timer, const char *section)
    {
      if (timer != nullptr)
        scope.emplace(*timer, section);
    }

  private:
    std::optional<dealii::TimerOutput::Scope> scope;
  };

  /// Seconds on a monotonic clock: the run's wall times outside the phases.
  inline double
  wall_clock()
  {
    return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
  }
} // namespace impm
