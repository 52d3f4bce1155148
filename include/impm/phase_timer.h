#pragma once

#include <deal.II/base/timer.h>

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
} // namespace impm
