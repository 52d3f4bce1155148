#pragma once

#include <impm/checkpoint/saved_state.h>

#include <limits>
#include <ostream>
#include <string>

namespace impm
{
  /**
   * The simulated time of a run: the time, the step and its size, the
   * schedule of the output (statistics rows and frames every `Postprocess/
   * Output interval`, the initial state and End time always), the smallest
   * and largest step for the summary, and the progress line.
   */
  class TimeControl
  {
  public:
    TimeControl(const double end_time, const double output_interval);

    /// More steps than a run can take (days at a microsecond per step).
    static constexpr double max_steps = 1e9;

    /// Whether End time is reached (to a relative 1e-12).
    bool
    finished() const
    {
      return time >= end_time - tolerance;
    }

    /**
     * The step to take for a stable step @p size: cut to End time. Throws
     * RunFailure when it is not positive, finite and large enough to
     * advance the time, or when End time is more than max_steps such steps
     * away.
     */
    double
    choose_time_step(const double size);

    /// The step that was taken, when the method shortened the chosen one.
    void
    set_taken_time_step(const double taken);

    /// time += dt, step += 1.
    void
    advance();

    /// The output schedule: the first output is the present state.
    void
    start_output_schedule()
    {
      next_output = time + output_interval;
    }
    bool
    output_due() const
    {
      return time >= next_output - tolerance || finished();
    }
    void
    schedule_next_output();
    /// Whether the step of choose_time_step() (not yet taken) ends where
    /// output_due() will hold.
    bool
    step_ends_in_output() const
    {
      return time + dt >= next_output - tolerance ||
             time + dt >= end_time - tolerance;
    }

    /// Before the first step of this run (a resumed one starts at the
    /// next 5 % after its time).
    void
    start_progress();

    /**
     * The progress line of the step just taken, every 5 % of End time, on
     * a terminal every 0.2 s (overwritten in place), and at the end.
     * @p wall_time: seconds of stepping so far.
     */
    void
    print_progress(std::ostream             &out,
                   const bool                live,
                   const double              wall_time,
                   const std::string        &solver_iterations,
                   const unsigned long long  n_particles,
                   const unsigned long long  n_cells);

    /// The scalars of this class, by name (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    const double end_time;
    const double output_interval;

    double             time = 0;
    double             dt   = 0;
    unsigned long long step = 0;
    /// The smallest and largest step taken (the last, cut to End time, not
    /// counted).
    double smallest_dt = std::numeric_limits<double>::infinity();
    double largest_dt  = 0;

  private:
    const double tolerance;
    double       next_output = 0;
    /// The progress line: the simulated time of the next line, the wall
    /// time of the last one.
    double next_progress_time = 0;
    double last_progress_wall = 0;
  };

  /// @p s seconds as "4.2 s", "12 min", "3 h".
  std::string
  format_seconds(const double s);
} // namespace impm
