#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/time_control.h>

#include <cmath>
#include <iomanip>
#include <sstream>

namespace impm
{
  std::string
  format_seconds(const double s)
  {
    std::ostringstream out;
    out << std::fixed << std::setprecision(s < 10 ? 1 : 0);
    if (s < 120)
      out << s << " s";
    else if (s < 7200)
      out << s / 60 << " min";
    else
      out << s / 3600 << " h";
    return out.str();
  }

  TimeControl::TimeControl(const double end_time, const double output_interval)
      : end_time(end_time)
      , output_interval(output_interval)
      , tolerance(1e-12 * end_time)
  {}

  double
  TimeControl::choose_time_step(const double size)
  {
    dt = std::min(size, end_time - time);
    if (dt == size)
      {
        smallest_dt = std::min(smallest_dt, dt);
        largest_dt  = std::max(largest_dt, dt);
      }
    if (!(dt > 0) || !std::isfinite(dt) || time + dt == time)
      throw RunFailure(
        "the time step dt = " + dealii::Utilities::to_string(dt) +
        " at time " + dealii::Utilities::to_string(time) + " (step " +
        std::to_string(step) +
        ") is not positive, finite and large enough to advance time: "
        "the run has become unstable; lower the CFL number.");
    // A step so small that End time is out of reach (a CFL number, a
    // density or a viscosity far out of range, an End time far away)
    // would run without progress for ever: stop and say why.
    const double steps_left = (end_time - time) / dt;
    if (steps_left > max_steps)
      throw RunFailure(
        "the time step dt = " + number_text(dt) + " at time " +
        number_text(time) + " (step " + std::to_string(step) +
        ") would need " + number_text(steps_left) +
        " more steps to reach End time = " + number_text(end_time) +
        ", more than the " + number_text(max_steps) +
        " a run can take: the run has become unstable (lower the CFL "
        "number), or End time, the CFL number, Fixed time step or a "
        "Material parameter that sets the step (a density, stiffness, sound "
        "speed or viscosity) is far out of range.");
    return dt;
  }

  void
  TimeControl::set_taken_time_step(const double taken)
  {
    if (taken != dt)
      smallest_dt = std::min(smallest_dt, taken);
    dt = taken;
  }

  void
  TimeControl::advance()
  {
    time += dt;
    ++step;
  }

  void
  TimeControl::schedule_next_output()
  {
    while (next_output <= time + tolerance)
      next_output += output_interval;
  }

  void
  TimeControl::start_progress()
  {
    // The first multiple of 5 % after the present time, by division (a
    // loop of additions never ends for a time far beyond End time).
    const double every = 0.05 * end_time;
    next_progress_time = (std::floor(std::max(time, 0.) / every) + 1) * every;
    last_progress_wall = 0;
  }

  void
  TimeControl::print_progress(std::ostream            &out,
                              const bool               live,
                              const double             wall_time,
                              const std::string       &solver_iterations,
                              const unsigned long long n_particles,
                              const unsigned long long n_cells)
  {
    // Not live: every 5 % of End time, and at least once a minute, so that
    // a slow run (a tiny step) shows its rate and the time it has left.
    if (!((live && wall_time - last_progress_wall > 0.2) ||
          (!live && (time >= next_progress_time ||
                     wall_time - last_progress_wall > 60)) ||
          finished()))
      return;
    const double       left = wall_time * (end_time - time) / std::max(time, 1e-300);
    std::ostringstream line;
    line << "step " << step << "  t = " << std::setprecision(4) << time << " / "
         << end_time << " s  dt = " << std::setprecision(3) << dt
         << "  solver it. " << solver_iterations << "  particles "
         << n_particles << "  cells " << n_cells << "  wall "
         << format_seconds(wall_time) << "  left " << format_seconds(left);
    if (live)
      out << '\r' << line.str() << "   " << std::flush;
    else
      out << line.str() << std::endl;
    last_progress_wall = wall_time;
    const double every = 0.05 * end_time;
    next_progress_time = (std::floor(time / every) + 1) * every;
  }

  void
  TimeControl::save(SavedState &state) const
  {
    state.set("time", time);
    state.set("step", double(step));
    state.set("dt", dt);
    state.set("next_output", next_output);
    state.set("smallest_dt", smallest_dt);
    state.set("largest_dt", largest_dt);
  }

  void
  TimeControl::load(const SavedState &state)
  {
    // The getters check that each value is finite and in range and name
    // the entry (doc/checkpoint.md, "What resume checks").
    time = state.get_at_least("time", 0.);
    // A time beyond End time would stop at once, and one far beyond it
    // (1e300) never leaves the output schedule's additions.
    if (time > end_time + tolerance)
      {
        std::ostringstream message;
        message << "the checkpoint " << state.source() << " is at t = " << time
                << " s, beyond this run's End time = " << end_time
                << " s: resume with a larger End time.";
        throw InputError(message.str());
      }
    step        = state.get_count("step");
    dt          = state.get_at_least("dt", 0.);
    next_output = state.get_at_least("next_output", 0.);
    // smallest_dt is infinite before the first full step.
    smallest_dt = state.get_vector("smallest_dt").at(0);
    if (!(smallest_dt >= 0))
      throw InputError("the checkpoint " + state.source() +
                       ": entry <smallest_dt> is negative or not a number.");
    largest_dt = state.get_at_least("largest_dt", 0.);
  }
} // namespace impm
