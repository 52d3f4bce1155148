#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/phase_timer.h>
#include <impm/core/simulator.h>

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
      Patterns::Selection("explicit|iMPM|WCMPM"),
      "explicit: the explicit MPM for solids (seed 2 section 2), Material/"
      "Model = linear elastic. iMPM: the incompressible MPM for free-surface "
      "flow (seed 1 sections 3-6). WCMPM: the weakly compressible MPM (seed 1 "
      "section 2) with the Equation of state. iMPM and WCMPM need Material/"
      "Model = Newtonian fluid and Dimension 2 or 3.");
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
    AdaptiveRefinement<dim>::declare_parameters(prm);
    LinearElastic<dim>::declare_parameters(prm);
    NewtonianFluid<dim>::declare_parameters(prm);
    IncompressibleMPM<dim>::declare_parameters(prm);
    MaterialPoints<dim>::declare_parameters(prm);
    CriticalTimeStep<dim>::declare_parameters(prm);
    Postprocessors<dim>::declare_parameters(prm);
    StabilityAnalysis<dim>::declare_parameters(prm);
    Checkpoint<dim>::declare_parameters(prm);
  }

  template <int dim>
  Simulator<dim>::Simulator(ParameterHandler  &prm,
                            const std::string &input_directory,
                            MPI_Comm           communicator,
                            std::ostream      &progress_stream)
      : grid(communicator)
      , timer_stream(progress_stream,
                     Utilities::MPI::this_mpi_process(communicator) == 0)
      , timer(communicator,
              timer_stream,
              TimerOutput::never,
              TimerOutput::wall_times)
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

    const std::string method_name = prm.get("Method");
    method =
      method_name == "iMPM"
        ? Method::iMPM
        : (method_name == "WCMPM" ? Method::WCMPM : Method::explicit_mpm);
    prm.enter_subsection("Material");
    const std::string model = prm.get("Model");
    prm.leave_subsection();
    const bool fluid_method = method != Method::explicit_mpm;
    if (fluid_method != (model == "Newtonian fluid"))
      throw InputError("Material/Model = " + model +
                       " does not go with Method = " + method_name +
                       ": Method = explicit takes Model = linear elastic, "
                       "Method = iMPM and WCMPM take Model = Newtonian "
                       "fluid.");
    if (fluid_method && dim == 1)
      throw InputError("Method = " + method_name +
                       " needs Dimension = 2 or 3, not 1.");
    if (fluid_method && stability_analysis_mode)
      throw InputError("Mode = stability analysis needs Method = explicit, "
                       "not " +
                       method_name + ".");

    grid.parse_parameters(prm);
    adaptive.parse_parameters(prm);
    material.parse_parameters(prm);
    points.parse_parameters(prm, input_directory);
    time_stepping.parse_parameters(prm);
    postprocessors.parse_parameters(prm);
    checkpoint.parse_parameters(prm);
    if ((checkpoint.interval > 0 || checkpoint.resume) &&
        time_stepping.scheme == "moving mesh" && !stability_analysis_mode)
      throw InputError(
        "Checkpoint/" +
        std::string(checkpoint.resume
                      ? "Resume = true"
                      : "Interval = " + std::to_string(checkpoint.interval)) +
        " is not available with Time stepping/Scheme = moving mesh (the "
        "moved grid is not checkpointed): use Interval = 0 and Resume = "
        "false, or Scheme = USL, USF or MUSL.");
    if (stability_analysis_mode)
      stability_analysis.parse_parameters(prm);
    if (fluid_method)
      {
        fluid.parse_parameters(prm);
        // The acoustic stand-in: wave modulus rho_0 c^2, sound speed c.
        acoustic.density = fluid.density;
        acoustic.lambda = fluid.density * fluid.sound_speed * fluid.sound_speed;
        acoustic.mu     = 0;
        acoustic.youngs_modulus = acoustic.lambda;
        material.density        = fluid.density;
      }
    if (points.gimp)
      {
        if (!fluid_method)
          throw InputError("Material points/Interpolation = GIMP needs "
                           "Method = iMPM or WCMPM (iGIMP, WCGIMP), not " +
                           method_name + ".");
        if (grid.static_refinement_levels > 0)
          throw InputError("Material points/Interpolation = GIMP needs a "
                           "grid without hanging nodes: Grid/Static "
                           "refinement/Levels must be 0, not " +
                           std::to_string(grid.static_refinement_levels) + ".");
        if (method == Method::WCMPM && time_stepping.fixed_time_step == 0 &&
            time_stepping.formula != CriticalTimeStepFormula::original)
          throw InputError("Material points/Interpolation = GIMP with Method "
                           "= WCMPM takes Time stepping/Critical time step "
                           "formula = original (the one- and two-cell "
                           "formulas are for the standard MPM functions).");
      }
    if (method == Method::WCMPM && fluid.surface_tension > 0)
      throw InputError(
        "Material/Surface tension coefficient = " +
        [&]() {
          prm.enter_subsection("Material");
          const std::string text = prm.get("Surface tension coefficient");
          prm.leave_subsection();
          return text;
        }() +
        " needs Method = iMPM (the ghost-fluid surface pressure); WCMPM "
        "takes 0.");
    if (adaptive.enabled)
      {
        const std::string why =
          dim == 1
            ? "Dimension = 1 (a serial grid; use Static refinement)"
            : (points.gimp
                 ? "Material points/Interpolation = GIMP (its node lattice "
                   "needs a grid without hanging nodes)"
                 : (time_stepping.scheme == "moving mesh"
                      ? "Time stepping/Scheme = moving mesh (the grid moves "
                        "with "
                        "the points)"
                      : (stability_analysis_mode
                           ? "Mode = stability analysis"
                           : (adaptive.criterion ==
                                    AdaptiveRefinement<
                                      dim>::Criterion::free_surface &&
                                  !fluid_method
                                ? "Method = explicit (no free surface: use "
                                  "Criterion = "
                                  "material)"
                                : ""))));
        if (!why.empty())
          throw InputError(
            "Grid/Adaptive refinement/Enabled = true does not go with " + why +
            ".");
      }
    mpm        = std::make_unique<ExplicitMPM<dim>>(grid,
                                             cells,
                                             points,
                                             method == Method::WCMPM ? acoustic
                                                                            : material,
                                             gravity);
    mpm->timer = &timer;
    if (method == Method::WCMPM)
      mpm->fluid = &fluid;
    if (points.gimp)
      mpm->gimp = &gimp;
    if (method == Method::iMPM)
      {
        impm = std::make_unique<IncompressibleMPM<dim>>(grid,
                                                        points,
                                                        *mpm,
                                                        fluid,
                                                        gravity,
                                                        cells,
                                                        level_set);
        impm->parse_parameters(prm);
        if (time_stepping.fixed_time_step == 0)
          impm->shorten_to_cfl = time_stepping.cfl_number;
        if (impm->advected_surface && grid.static_refinement_levels > 0)
          throw InputError(
            "Incompressible/Free surface = advected level set needs a grid "
            "without hanging nodes (its WENO stencils are uniform): Grid/"
            "Static refinement/Levels must be 0, not " +
            std::to_string(grid.static_refinement_levels) + ".");
        if (impm->advected_surface && adaptive.enabled)
          throw InputError(
            "Incompressible/Free surface = advected level set needs a grid "
            "without hanging nodes (its WENO stencils are uniform): Grid/"
            "Adaptive refinement/Enabled must be false.");
        adaptive.transferred_fields.push_back(&impm->pressure_problem.pressure);
        // The advected surface is state, not rebuilt from the points: it
        // moves with its cells when the ranks are repartitioned.
        if (impm->advected_surface)
          adaptive.transferred_fields.push_back(&level_set.phi);
      }
  }

  template <int dim>
  void
  Simulator<dim>::update_cell_fields()
  {
    if (method == Method::explicit_mpm)
      return;
    cells.update(grid.get_triangulation());
    if (points.gimp)
      gimp.update(cells, grid);
    if (impm) // the advected surface must not be rebuilt from the points
      impm->update_free_surface();
    else
      level_set.compute(cells, points);
    if (impm && impm->pressure_problem.pressure.size() != cells.n_cells())
      impm->pressure_problem.pressure.assign(cells.n_cells(), 0.);
    if (method != Method::WCMPM)
      return;
    // The mean particle pressure per cell.
    using Props = ParticleProperties<dim>;
    cell_pressure.assign(cells.n_cells(), 0.);
    for (const unsigned int c : cells.owned_cells)
      {
        const auto &cell = cells.cells[c];
        const auto  n    = points.handler.n_particles_in_cell(cell);
        if (n == 0)
          continue;
        double sum = 0;
        for (const auto &particle : points.handler.particles_in_cell(cell))
          sum -= trace(read_symmetric_tensor<dim>(
                   &particle.get_properties()[Props::stress])) /
                 dim;
        cell_pressure[c] = sum / n;
      }
    cells.exchange_to_ghosts(cell_pressure);
  }

  template <int dim>
  SimulationState<dim>
  Simulator<dim>::state() const
  {
    SimulationState<dim> s{grid, points, time};
    if (method == Method::explicit_mpm)
      s.material = &material;
    s.dt         = dt;
    s.nodal_mass = &mpm->mass;
    if (method != Method::explicit_mpm)
      {
        s.cells     = &cells;
        s.level_set = &level_set;
        s.pressure  = method == Method::iMPM ? &impm->pressure_problem.pressure
                                             : &cell_pressure;
      }
    if (impm)
      {
        s.pressure_iterations = impm->pressure_problem.last_iterations;
        s.divergence_ratio    = impm->last_divergence_ratio;
      }
    return s;
  }

  template <int dim>
  double
  Simulator<dim>::finest_cell_size() const
  {
    const unsigned int levels =
      std::max(grid.static_refinement_levels,
               adaptive.enabled ? adaptive.maximum_level : 0u);
    return grid.cell_size / (1u << levels);
  }

  template <int dim>
  void
  Simulator<dim>::adapt_grid(const bool initial)
  {
    if constexpr (dim == 1)
      {
        (void)initial;
        return;
      }
    const bool parallel = Utilities::MPI::n_mpi_processes(communicator) > 1;
    if (!adaptive.enabled && !parallel)
      return;
    TimerOutput::Scope phase(timer, "refinement");
    // At the set-up, one level per pass, each on points seeded anew.
    const unsigned int passes =
      initial && adaptive.enabled
        ? std::max(adaptive.maximum_level, grid.static_refinement_levels)
        : 1;
    for (unsigned int pass = 0; pass < passes; ++pass)
      {
        bool flagged = false;
        if (adaptive.enabled)
          {
            cells.update(grid.get_triangulation());
            if (adaptive.criterion ==
                AdaptiveRefinement<dim>::Criterion::free_surface)
              {
                // The surface of the points where they are now.
                if (impm)
                  impm->update_free_surface();
                else
                  level_set.compute(cells, points);
              }
            flagged = adaptive.flag_cells(grid, cells, level_set, points);
          }
        // Repartition on its own only when the points are out of balance.
        if (!flagged && !(parallel && adaptive.imbalance(grid, points) >
                                        (initial ? 1.0 : 1.1)))
          break;
        if (!flagged)
          for (const auto &cell :
               grid.get_triangulation().active_cell_iterators())
            {
              cell->clear_refine_flag();
              cell->clear_coarsen_flag();
            }
        adaptive.execute(grid, points);
        if (impm && impm->advected_surface) // its ghosts and cell types
          {
            cells.update(grid.get_triangulation());
            cells.exchange_to_ghosts(level_set.phi);
            level_set.type.resize(cells.n_cells());
            for (unsigned int c = 0; c < cells.n_cells(); ++c)
              level_set.type[c] =
                level_set.phi[c] < 0 ? CellType::fluid : CellType::air;
          }
        if (initial && flagged)
          points.seed(grid, material.density);
        else if (flagged)
          adaptive.split_and_merge(grid, cells, points, time);
        mpm->reinit_nodal_fields();
        update_cell_fields();
      }
  }

  template <int dim>
  void
  Simulator<dim>::setup()
  {
    if (checkpoint.resume)
      checkpoint.load(*this); // grid with dofs, points, cell fields, scalars
    else
      {
        grid.create_triangulation();
        grid.setup_dofs();
        points.seed(grid, material.density);
      }
    if (time_stepping.fixed_time_step == 0 && method != Method::iMPM)
      mpm->time_step_sums = &time_stepping;
    adaptive.initialize(grid, points);
    mpm->reinit_nodal_fields();
    update_cell_fields();
    // A resumed run goes on with the checkpoint's grid and partition; the
    // next step that is a multiple of Interval adapts and balances it, as
    // the uninterrupted run would.
    if (!checkpoint.resume)
      adapt_grid(/*initial=*/true);
    postprocessors.initialize(state());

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
    if (postprocessors.output_format != "none")
      writer =
        std::make_unique<OutputWriter<dim>>(output_directory,
                                            communicator,
                                            postprocessors.output_format);
    if (checkpoint.resume) // postprocessors, statistics rows, output records
      checkpoint.finish_load(*this);
    is_set_up = true;
  }

  template <int dim>
  void
  Simulator<dim>::write_output()
  {
    TimerOutput::Scope phase(timer, "output");
    // The module phases of the output are the output's.
    TimerOutput *const module_timer = mpm->timer;
    mpm->timer                      = nullptr;
    // Nodal fields for the grid output: the P2G of the present state.
    update_cell_fields();
    mpm->extend_active_region(); // the points' cells after the sort
    mpm->particle_to_grid();
    std::vector<double> row = {
      time,
      static_cast<double>(step),
      dt,
      static_cast<double>(points.handler.n_global_particles()),
      static_cast<double>(grid.get_triangulation().n_global_active_cells()),
      wall_clock() - start_wall_time,
      static_cast<double>(points.n_removed())};
    for (const double v : postprocessors.values(state()))
      row.push_back(v);
    statistics->add_row(row);
    if (writer)
      {
        mpm->update_grid(0., time);
        const auto s = state();
        writer->write(time, grid, points, *mpm, s.level_set, s.pressure);
      }
    mpm->timer = module_timer;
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
      progress_stream << "impm: " << dim << "D "
                      << (method == Method::iMPM
                            ? std::string("iMPM")
                            : (method == Method::WCMPM
                                 ? "WCMPM (" + time_stepping.scheme + ")"
                                 : "explicit MPM (" + time_stepping.scheme +
                                     ")"))
                      << ", " << n_particles << " material points, "
                      << grid.get_triangulation().n_global_active_cells()
                      << " cells, "
                      << Utilities::MPI::n_mpi_processes(communicator)
                      << " MPI rank(s), to t = " << end_time << " s; output in "
                      << output_directory << std::endl;

    if (!checkpoint.resumed_from.empty())
      {
        // The rows and frames up to the checkpoint are there already.
        if (root)
          progress_stream << "impm: resuming from " << checkpoint.resumed_from
                          << " at step " << step << ", t = " << time << " s"
                          << std::endl;
      }
    else
      {
        write_output();
        next_output = time + postprocessors.output_interval;
      }
    // A resumed run counts the wall time of the steps before it.
    const double loop_start      = wall_clock() - stepping_wall_time;
    double       last_progress   = loop_start;
    double       next_progress_t = 0.05 * end_time;
    while (next_progress_t <= time)
      next_progress_t += 0.05 * end_time;
    const double time_tolerance = 1e-12 * end_time;

    while (time < end_time - time_tolerance)
      {
        // The step is chosen inside mpm->step, right after the P2G pass
        // that collected the formula's per-cell sums.
        const auto choose_time_step = [&]() {
          const double formula_start = wall_clock();
          double       step_size     = 0;
          if (method == Method::iMPM)
            {
              TimeStepLimit limit = TimeStepLimit::fixed;
              step_size =
                time_stepping.fixed_time_step > 0
                  ? time_stepping.fixed_time_step
                  : impm->stable_time_step(time_stepping.cfl_number,
                                           time_stepping.maximum_time_step,
                                           limit);
              ++limit_counts[static_cast<unsigned int>(limit)];
            }
          else
            {
              TimerOutput::Scope phase(timer, "time step");
              step_size = time_stepping.time_step(
                grid,
                points,
                method == Method::WCMPM ? acoustic : material,
                mpm->moving_mesh_started ? &mpm->displacement : nullptr,
                /*use_collected_sums=*/true);
              if (method == Method::WCMPM && time_stepping.fixed_time_step == 0)
                step_size =
                  std::min(step_size,
                           time_stepping.cfl_number *
                             fluid.viscous_time_step(finest_cell_size()));
            }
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
        if (checkpoint.interval > 0) // what a failed step falls back to
          {
            stepping_wall_time = wall_clock() - loop_start;
            checkpoint.snapshot(*this);
          }
        if (points.gimp) // the node lattice, rebuilt if the grid changed
          {
            cells.update(grid.get_triangulation());
            gimp.update(cells, grid);
          }
        try
          {
            if (impm)
              {
                // The step may have been shortened after the solve.
                const double taken = impm->step(choose_time_step, time);
                if (taken != dt)
                  smallest_dt = std::min(smallest_dt, taken);
                dt = taken;
              }
            else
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
            // The state at the start of the failed step, to resume from
            // (with a smaller step, say).
            if (checkpoint.write_failure(*this) && root)
              progress_stream << "impm: checkpoint of step " << step
                              << " (t = " << time
                              << " s, the start of the failed step) written to "
                              << output_directory << "/checkpoint" << std::endl;
            throw;
          }
        time += dt;
        ++step;
        particle_steps += points.handler.n_global_particles();
        if (step % adaptive.interval == 0)
          adapt_grid(/*initial=*/false);

        const bool output_now = time >= next_output - time_tolerance ||
                                time >= end_time - time_tolerance;
        if (output_now)
          {
            write_output();
            while (next_output <= time + time_tolerance)
              next_output += postprocessors.output_interval;
          }
        if (checkpoint.interval > 0 && step % checkpoint.interval == 0)
          {
            stepping_wall_time = wall_clock() - loop_start;
            checkpoint.write(*this);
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
                 << dt << "  solver it. "
                 << (impm
                       ? std::to_string(impm->pressure_problem.last_iterations)
                       : std::string("-"))
                 << "  particles " << points.handler.n_global_particles()
                 << "  cells "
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
    std::ostringstream pressure_summary;
    if (impm)
      {
        const auto  &pp = impm->pressure_problem;
        const double assembly =
          Utilities::MPI::max(pp.assembly_time, communicator);
        const double setup = Utilities::MPI::max(pp.setup_time, communicator);
        const double cg    = Utilities::MPI::max(pp.cg_time, communicator);
        const double level_set_wall =
          Utilities::MPI::max(impm->level_set_time, communicator);
        const double per_cell = 1e6 / std::max<double>(pp.total_fluid_cells, 1);
        pressure_summary
          << "impm: pressure solve: " << pp.n_solves << " solves of "
          << std::setprecision(3)
          << pp.total_fluid_cells / std::max(pp.n_solves, 1u)
          << " fluid cells on average, "
          << static_cast<double>(pp.total_iterations) /
               std::max(pp.n_solves, 1u)
          << " CG iterations on average, " << (assembly + setup + cg) * per_cell
          << " us per fluid cell (assembly " << assembly * per_cell
          << ", preconditioner " << setup * per_cell << ", CG " << cg * per_cell
          << "), preconditioner set up " << pp.n_setups << " times; level set "
          << level_set_wall * per_cell << " us per fluid cell; "
          << std::setprecision(2)
          << 100 * (assembly + setup + cg) /
               std::max(stepping_wall_time, 1e-300)
          << "% of the run in the pressure solve. Time step limited by";
        if (impm->n_shortened_steps > 0)
          pressure_summary << " (" << impm->n_shortened_steps
                           << " shortened after the pressure solve, where "
                              "points would cross more than a cell)";
        const unsigned long long n_steps =
          std::max<unsigned long long>(step, 1);
        bool first = true;
        for (unsigned int l = 0; l < limit_counts.size(); ++l)
          if (limit_counts[l] > 0)
            {
              pressure_summary
                << (first ? " " : ", ")
                << time_step_limit_name(static_cast<TimeStepLimit>(l)) << " in "
                << std::setprecision(3) << 100. * limit_counts[l] / n_steps
                << "%";
              first = false;
            }
        pressure_summary << " of the steps. Interior divergence after the "
                            "correction / before: mean "
                         << std::setprecision(3)
                         << impm->divergence_ratio_sum /
                              std::max(impm->n_divergence_ratios, 1u)
                         << ", largest " << impm->divergence_ratio_max << ".";
      }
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
        if (time_stepping.fixed_time_step == 0 && !impm)
          progress_stream << ", " << std::setprecision(2)
                          << 100 * time_step_wall_time /
                               std::max(stepping_wall_time, 1e-300)
                          << "% of it in the critical time step";
        if (adaptive.n_adaptations > 0)
          progress_stream << ", grid adapted or repartitioned "
                          << adaptive.n_adaptations << " times ("
                          << adaptive.n_split << " points split, "
                          << adaptive.n_merged << " merged away; "
                          << grid.get_triangulation().n_global_active_cells()
                          << " cells at the end)";
        if (points.n_removed() > 0)
          progress_stream << ", " << points.n_removed()
                          << " material points left through open boundaries";
        progress_stream << std::endl;
        if (impm)
          progress_stream << pressure_summary.str() << std::endl;
        if (checkpoint.n_written > 0)
          progress_stream << "impm: " << checkpoint.n_written
                          << " checkpoints written to " << output_directory
                          << "/checkpoint, the last " << std::setprecision(3)
                          << checkpoint.last_size / 1e6 << " MB in "
                          << format_seconds(checkpoint.last_write_time)
                          << std::endl;
      }
    // Where the time went (collective: min, mean and max over the ranks).
    timer.print_wall_time_statistics(communicator);
  }

  template class Simulator<1>;
  template class Simulator<2>;
  template class Simulator<3>;
} // namespace impm
