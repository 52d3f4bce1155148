#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/exceptions.h>
#include <impm/parameter_tools.h>
#include <impm/simulator.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <unistd.h>

namespace impm
{
  namespace
  {
    double
    wall_clock()
    {
      return std::chrono::duration<double>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
    }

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
  } // namespace

  template <int dim>
  void
  Simulator<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.declare_entry("Dimension",
                      "2",
                      Patterns::Integer(1, 3),
                      "Space dimension of the run: 1, 2 or 3.");
    prm.declare_entry(
      "Method",
      "explicit",
      Patterns::Selection("explicit"),
      "explicit: the explicit MPM for solids (seed 2 section 2).");
    prm.declare_entry(
      "Mode",
      "simulate",
      Patterns::Selection("simulate|stability analysis"),
      "simulate: run the time loop to End time. stability analysis: no "
      "simulation; the exact critical time step of a one-point-per-cell "
      "layout against the formulas, written to stability.csv (Dimension 1 "
      "and 2, subsection Stability analysis).");
    prm.declare_entry("End time",
                      "1",
                      Patterns::Double(0),
                      "Simulated end time (s), > 0.");
    prm.declare_entry(
      "Output directory",
      "output",
      Patterns::DirectoryName(),
      "Folder for statistics.csv and the VTU files, relative to the "
      "working directory; created when missing. --output-directory "
      "overrides it.");
    prm.enter_subsection("Gravity");
    prm.declare_entry(
      "Vector",
      dim == 1 ? "0" : (dim == 2 ? "0, -9.81" : "0, -9.81, 0"),
      Patterns::List(Patterns::Double(), dim, dim),
      "Gravitational acceleration (m/s^2), Dimension components. y is up "
      "in 2D and 3D.");
    prm.leave_subsection();

    BackgroundGrid<dim>::declare_parameters(prm);
    LinearElastic<dim>::declare_parameters(prm);
    MaterialPoints<dim>::declare_parameters(prm);
    CriticalTimeStep<dim>::declare_parameters(prm);
    Postprocessors<dim>::declare_parameters(prm);
    StabilityAnalysis<dim>::declare_parameters(prm);
  }

  template <int dim>
  Simulator<dim>::Simulator(ParameterHandler  &prm,
                            const std::string &input_directory,
                            MPI_Comm           communicator,
                            std::ostream      &progress_stream)
      : grid(communicator)
      , communicator(communicator)
      , progress_stream(progress_stream)
  {
    stability_analysis_mode = prm.get("Mode") == "stability analysis";
    end_time                = prm.get_double("End time");
    require_positive("End time", end_time);
    output_directory = prm.get("Output directory");
    prm.enter_subsection("Gravity");
    const Point<dim> g = parse_point<dim>(prm, "Vector");
    prm.leave_subsection();
    gravity = g;

    grid.parse_parameters(prm);
    material.parse_parameters(prm);
    points.parse_parameters(prm, input_directory);
    time_stepping.parse_parameters(prm);
    postprocessors.parse_parameters(prm);
    if (stability_analysis_mode)
      stability_analysis.parse_parameters(prm);
  }

  template <int dim>
  void
  Simulator<dim>::setup()
  {
    grid.create_triangulation();
    grid.setup_dofs();
    points.seed(grid, material.density);
    mpm = std::make_unique<ExplicitMPM<dim>>(grid, points, material, gravity);
    if (time_stepping.fixed_time_step == 0)
      mpm->time_step_sums = &time_stepping;
    mpm->reinit_nodal_fields();
    postprocessors.initialize({grid, points, time});

    // The output directory, created by rank 0; a failure stops every rank.
    std::string error;
    if (Utilities::MPI::this_mpi_process(communicator) == 0)
      {
        std::error_code code;
        std::filesystem::create_directories(output_directory, code);
        if (code || !std::filesystem::is_directory(output_directory))
          error = "cannot create the output directory " + output_directory +
                  ": " + code.message();
      }
    error = Utilities::MPI::broadcast(communicator, error, 0);
    if (!error.empty())
      throw OutputError(error);

    std::vector<std::string> columns = {"time",
                                        "step",
                                        "dt",
                                        "n_particles",
                                        "n_cells",
                                        "wall_time",
                                        "n_removed"};
    for (const auto &c : postprocessors.column_names())
      columns.push_back(c);
    statistics =
      std::make_unique<StatisticsFile>(output_directory + "/statistics.csv",
                                       columns,
                                       communicator);
    if (postprocessors.output_format == "vtu")
      writer =
        std::make_unique<OutputWriter<dim>>(output_directory, communicator);
    is_set_up = true;
  }

  template <int dim>
  void
  Simulator<dim>::write_output()
  {
    // Nodal fields for the grid output: the P2G of the present state.
    mpm->particle_to_grid();
    std::vector<double> row = {
      time,
      static_cast<double>(step),
      dt,
      static_cast<double>(points.handler.n_global_particles()),
      static_cast<double>(grid.get_triangulation().n_global_active_cells()),
      wall_clock() - start_wall_time,
      static_cast<double>(points.n_removed())};
    for (const double v : postprocessors.values({grid, points, time}))
      row.push_back(v);
    statistics->add_row(row);
    if (writer)
      {
        mpm->update_grid(0., time);
        writer->write(time, grid, points, *mpm);
      }
  }

  template <int dim>
  void
  Simulator<dim>::run()
  {
    start_wall_time = wall_clock();
    if (stability_analysis_mode)
      {
        grid.create_triangulation();
        grid.setup_dofs();
        stability_analysis.run(grid,
                               material,
                               output_directory,
                               progress_stream);
        return;
      }
    if (!is_set_up)
      setup();
    const bool root = Utilities::MPI::this_mpi_process(communicator) == 0;
    const bool live =
      root && &progress_stream == &std::cout && isatty(STDOUT_FILENO);

    const auto n_particles = points.handler.n_global_particles();
    if (root)
      progress_stream << "impm: " << dim << "D explicit MPM ("
                      << time_stepping.scheme << "), " << n_particles
                      << " material points, "
                      << grid.get_triangulation().n_global_active_cells()
                      << " cells, "
                      << Utilities::MPI::n_mpi_processes(communicator)
                      << " MPI rank(s), to t = " << end_time << " s; output in "
                      << output_directory << std::endl;

    write_output();
    double       next_output     = time + postprocessors.output_interval;
    const double loop_start      = wall_clock();
    double       last_progress   = loop_start;
    double       next_progress_t = 0.05 * end_time;
    const double time_tolerance  = 1e-12 * end_time;

    while (time < end_time - time_tolerance)
      {
        // The step is chosen inside mpm->step, right after the P2G pass
        // that collected the formula's per-cell sums.
        const auto choose_time_step = [&]() {
          const double formula_start = wall_clock();
          const double step_size =
            time_stepping.time_step(grid,
                                    points,
                                    material,
                                    mpm->moving_mesh_started
                                      ? &mpm->displacement
                                      : nullptr,
                                    /*use_collected_sums=*/true);
          time_step_wall_time += wall_clock() - formula_start;
          dt = std::min(step_size, end_time - time);
          if (dt == step_size)
            {
              smallest_dt = std::min(smallest_dt, dt);
              largest_dt  = std::max(largest_dt, dt);
            }
          if (!(dt > 0) || !std::isfinite(dt) || time + dt == time)
            throw RunFailure(
              "the time step dt = " + Utilities::to_string(dt) + " at time " +
              Utilities::to_string(time) + " (step " + std::to_string(step) +
              ") is not positive, finite and large enough to advance time: "
              "the run has become unstable; lower the CFL number.");
          return dt;
        };
        try
          {
            mpm->step(parse_stress_update_scheme(time_stepping.scheme),
                      choose_time_step,
                      time);
          }
        catch (const RunFailure &)
          {
            // Keep what there is: the present state of the points as the
            // last output frame and statistics row.
            stepping_wall_time = wall_clock() - loop_start;
            try
              {
                write_output();
              }
            catch (const RunFailure &)
              {
                // The state itself is not finite: the original failure is
                // the one to report.
              }
            throw;
          }
        time += dt;
        ++step;
        particle_steps += n_particles;

        const bool output_now = time >= next_output - time_tolerance ||
                                time >= end_time - time_tolerance;
        if (output_now)
          {
            write_output();
            while (next_output <= time + time_tolerance)
              next_output += postprocessors.output_interval;
          }

        const double now = wall_clock();
        if (root && ((live && now - last_progress > 0.2) ||
                     (!live && time >= next_progress_t) ||
                     time >= end_time - time_tolerance))
          {
            const double elapsed = now - loop_start;
            const double left =
              elapsed * (end_time - time) / std::max(time, 1e-300);
            std::ostringstream line;
            line << "step " << step << "  t = " << std::setprecision(4) << time
                 << " / " << end_time << " s  dt = " << std::setprecision(3)
                 << dt << "  solver it. -  particles "
                 << points.handler.n_global_particles() << "  cells "
                 << grid.get_triangulation().n_global_active_cells()
                 << "  wall " << format_seconds(elapsed) << "  left "
                 << format_seconds(left);
            if (live)
              progress_stream << '\r' << line.str() << "   " << std::flush;
            else
              progress_stream << line.str() << std::endl;
            last_progress = now;
            while (next_progress_t <= time)
              next_progress_t += 0.05 * end_time;
          }
      }
    stepping_wall_time = wall_clock() - loop_start;
    if (root)
      {
        if (live)
          progress_stream << '\n';
        const double rate = particle_steps /
                            std::max(stepping_wall_time, 1e-300) /
                            Utilities::MPI::n_mpi_processes(communicator);
        progress_stream << "impm: done, " << step << " steps in "
                        << format_seconds(stepping_wall_time) << " ("
                        << std::setprecision(4) << rate / 1e6
                        << " million particle-steps/s per core)";
        if (largest_dt > 0)
          progress_stream << ", dt from " << std::setprecision(3) << smallest_dt
                          << " to " << largest_dt << " s";
        if (time_stepping.fixed_time_step == 0)
          progress_stream << ", " << std::setprecision(2)
                          << 100 * time_step_wall_time /
                               std::max(stepping_wall_time, 1e-300)
                          << "% of it in the critical time step";
        if (points.n_removed() > 0)
          progress_stream << ", " << points.n_removed()
                          << " material points left through open boundaries";
        progress_stream << std::endl;
      }
  }

  template class Simulator<1>;
  template class Simulator<2>;
  template class Simulator<3>;
} // namespace impm
