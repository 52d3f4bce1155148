// Simulator: set-up, grid adaptation, output and checkpoints (the verbs the
// time loop of simulator.cc calls).
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/phase_timer.h>
#include <impm/core/simulator.h>
#include <impm/core/stop_signal.h>

#include <filesystem>
#include <sstream>

namespace impm
{
  template <int dim>
  void
  Simulator<dim>::setup()
  {
    if (checkpoint.resume)
      resume(); // grid with dofs, points, cell fields, scalars
    else
      {
        grid.create_triangulation();
        adaptive.partition_for_seeding(grid, points);
        grid.setup_dofs();
        points.seed(grid, bodies.reference_densities());
      }
    adaptive.initialize(grid, points);
    method->reinit_nodal_fields();
    update_cell_fields();
    // A resumed run goes on with the checkpoint's grid, partitioned as the
    // run that wrote it went on; the next step that is a multiple of
    // Interval adapts and balances it, as the uninterrupted run would.
    if (checkpoint.resume)
      partition_as_after_checkpoint();
    if (!checkpoint.resume)
      {
        adapt_grid(/*initial=*/true);
        method->initialize_state();
      }
    postprocessors.initialize(state());

    // The output directory, created by rank 0; a failure stops every rank.
    const std::string &directory = parameters.output_directory;
    std::string        error;
    if (Utilities::MPI::this_mpi_process(communicator) == 0)
      {
        std::error_code code;
        std::filesystem::create_directories(directory, code);
        if (code || !std::filesystem::is_directory(directory))
          error = "cannot create the output directory " + directory + ": " +
                  code.message();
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
    if (grid.inflow.exists())
      columns.push_back("n_injected");
    for (const auto &c : postprocessors.column_names())
      columns.push_back(c);
    statistics = std::make_unique<StatisticsFile>(directory + "/statistics.csv",
                                                  columns,
                                                  communicator);
    if (postprocessors.output_format != OutputFormat::none)
      writer = std::make_unique<OutputWriter<dim>>(
        directory,
        communicator,
        postprocessors.output_format,
        postprocessors.outputs_per_grid_frame,
        postprocessors.output_fields);
    if (checkpoint.resume) // postprocessors, statistics rows, output records
      finish_resume();
    is_set_up = true;
  }

  template <int dim>
  void
  Simulator<dim>::update_cell_fields()
  {
    method->update_cell_fields();
  }

  template <int dim>
  SimulationState<dim>
  Simulator<dim>::state() const
  {
    SimulationState<dim> s{grid, points, time_control->time};
    s.dt = time_control->dt;
    method->fill_state(s);
    return s;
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
    // At the set-up, one level per pass, each on points seeded anew: the
    // refinement from Cell size up and the coarsening down to the coarsest
    // level.
    const unsigned int passes =
      initial && adaptive.enabled ?
        std::max(adaptive.maximum_level, grid.static_refinement_levels) +
          std::max(0, -adaptive.coarsest_level(grid)) :
        1;
    for (unsigned int pass = 0; pass < passes; ++pass)
      {
        bool flagged = false;
        if (adaptive.enabled)
          {
            cells.update(grid);
            if (adaptive.criterion ==
                AdaptiveRefinement<dim>::Criterion::free_surface)
              method->update_free_surface(); // where the points are now
            flagged =
              adaptive.flag_cells(grid, cells, level_set, points, initial);
          }
        // Repartition on its own only when the points are out of balance,
        // at the set-up too: there they were seeded on cells partitioned by
        // their expected count (partition_for_seeding).
        if (!flagged && !(parallel && adaptive.imbalance(grid, points) > 1.1))
          break;
        if (!flagged)
          for (const auto &cell :
               grid.get_triangulation().active_cell_iterators())
            {
              cell->clear_refine_flag();
              cell->clear_coarsen_flag();
            }
        adaptive.execute(grid, cells, points);
        method->after_grid_change();
        if (initial && flagged)
          points.seed(grid, bodies.reference_densities());
        else if (flagged)
          adaptive.split_and_merge(grid, cells, points, time_control->time);
        method->reinit_nodal_fields();
        update_cell_fields();
      }
  }

  template <int dim>
  void
  Simulator<dim>::partition_as_after_checkpoint()
  {
    if (dim == 1 || Utilities::MPI::n_mpi_processes(communicator) == 1)
      return;
    TimerOutput::Scope phase(timer, "refinement");
    for (const auto &cell : grid.get_triangulation().active_cell_iterators())
      {
        cell->clear_refine_flag();
        cell->clear_coarsen_flag();
      }
    adaptive.execute(grid, cells, points);
    method->after_grid_change();
    method->reinit_nodal_fields();
    update_cell_fields();
  }

  template <int dim>
  void
  Simulator<dim>::write_output(const bool whole)
  {
    TimerOutput::Scope phase(timer, "output");
    // The module phases of the output are the output's.
    ExplicitMPM<dim>  &mpm          = method->transfer();
    TimerOutput *const module_timer = mpm.timer;
    mpm.timer                       = nullptr;
    // Nodal fields for the grid output: the P2G of the present state.
    update_cell_fields();
    mpm.extend_active_region(); // the points' cells after the sort
    mpm.particle_to_grid();
    const TimeControl  &time = *time_control;
    std::vector<double> row  = {
      time.time,
      static_cast<double>(time.step),
      time.dt,
      static_cast<double>(points.handler.n_global_particles()),
      static_cast<double>(grid.n_box_cells),
      wall_clock() - start_wall_time,
      static_cast<double>(points.n_removed())};
    if (grid.inflow.exists())
      row.push_back(static_cast<double>(points.n_injected()));
    for (const double v : postprocessors.values(state()))
      row.push_back(v);
    for (const std::string &column : statistics->add_row(row))
      if (Utilities::MPI::this_mpi_process(communicator) == 0)
        progress_stream << "impm: note: " << column << " is undefined at t = "
                        << time.time
                        << " and written as nan in statistics.csv (see "
                           "doc/output.md for when)."
                        << std::endl;
    if (writer)
      {
        const bool with_grid =
          writer->writes_grid_frame(whole || time.finished());
        if (with_grid) // the grid frame's nodal velocity
          mpm.update_grid(0., time.time);
        const auto s = state();
        writer->write(
          time.time, grid, points, mpm, s.level_set, s.pressure, with_grid);
      }
    mpm.timer = module_timer;
  }

  template <int dim>
  void
  Simulator<dim>::stop_on_signal(const bool output_written,
                                 const bool checkpoint_written)
  {
    stepping_wall_time = wall_clock() - loop_start;
    if (!output_written)
      write_output(/*whole=*/true);
    if (checkpoint.interval > 0 && !checkpoint_written)
      write_checkpoint();
    std::ostringstream message;
    message << "it was stopped by " << StopSignal::name() << " after step "
            << time_control->step << " (t = " << time_control->time
            << " s); that state is the last statistics row"
            << (writer ? " and frame" : "");
    if (checkpoint.interval > 0)
      message << ", and " << parameters.output_directory
              << "/checkpoint resumes it (Checkpoint/Resume = true)";
    else
      message << " (with Checkpoint/Interval > 0 it could be resumed)";
    throw RunFailure(message.str());
  }

  template <int dim>
  void
  Simulator<dim>::keep_failed_state()
  {
    // Keep what there is: the present state of the points as the last
    // output frame and statistics row.
    stepping_wall_time = wall_clock() - loop_start;
    try
      {
        write_output(/*whole=*/true);
      }
    catch (const RunFailure &)
      {
        // The state itself is not finite: the original failure is the one
        // to report.
      }
    // The state at the start of the failed step, to resume from (with a
    // smaller step, say). The grid does not change within a step.
    if (!failure_snapshot || !points.restore(grid))
      return;
    const bool root = Utilities::MPI::this_mpi_process(communicator) == 0;
    try
      {
        checkpoint.write(*failure_snapshot,
                         grid,
                         points,
                         parameters.output_directory);
      }
    catch (const OutputError &e)
      {
        if (root)
          progress_stream << "impm: the checkpoint of the failed step could "
                             "not be written: "
                          << e.what() << std::endl;
        return;
      }
    if (root)
      progress_stream << "impm: checkpoint of step " << time_control->step
                      << " (t = " << time_control->time
                      << " s, the start of the failed step) written to "
                      << parameters.output_directory << "/checkpoint"
                      << std::endl;
  }

  template <int dim>
  void
  Simulator<dim>::write_checkpoint()
  {
    stepping_wall_time = wall_clock() - loop_start;
    checkpoint.write(collect_checkpoint(),
                     grid,
                     points,
                     parameters.output_directory);
    method->after_checkpoint();
  }

  template <int dim>
  typename Checkpoint<dim>::Contents
  Simulator<dim>::collect_checkpoint() const
  {
    typename Checkpoint<dim>::Contents contents;
    SavedState                        &s = contents.state;
    s.set("dimension", dim);
    s.set_string("method", method_name(parameters.method));
    grid.save(s);
    grid.inflow.save(s);
    points.save(s);
    time_control->save(s);
    s.set("wall_time", wall_clock() - start_wall_time);
    s.set("stepping_wall_time", stepping_wall_time);
    s.set("particle_steps", double(particle_steps));
    s.set("time_step_wall_time", time_step_wall_time);
    method->save(s);
    contents.cell_fields = method->save_cell_fields();
    if (statistics)
      statistics->save(s);
    if (writer)
      writer->save(s);
    postprocessors.save(s);
    return contents;
  }

  template <int dim>
  void
  Simulator<dim>::resume()
  {
    resumed_state = checkpoint.read_state(parameters.output_directory,
                                          communicator);
    const SavedState &s = resumed_state;
    // The run must be the one that wrote it.
    const bool has_dimension =
      s.has("dimension") && s.get_vector("dimension").size() == 1;
    const std::string saved_method =
      s.strings.count("method") ? s.get_string("method") : "?";
    if (!has_dimension || s.get_vector("dimension")[0] != dim ||
        saved_method != method_name(parameters.method))
      throw InputError(
        "the checkpoint " + s.source() +
        " was written by a run with Dimension = " +
        (has_dimension ? std::to_string(int(s.get_vector("dimension")[0])) :
                         "?") +
        " and Method = " + saved_method + "; this run has Dimension = " +
        std::to_string(dim) + " and Method = " +
        method_name(parameters.method) +
        ". Checkpoint/Resume = true needs the Dimension and Method of the "
        "checkpoint.");
    grid.check_saved(s);
    grid.inflow.load(s);
    points.load(s); // checks the property layout before the forest is read
    const auto fields =
      checkpoint.load_forest(grid,
                             points,
                             cells,
                             s,
                             static_cast<unsigned int>(s.get("n_cell_fields")));
    time_control->load(s);
    stepping_wall_time  = s.get("stepping_wall_time");
    particle_steps      = s.get_count("particle_steps");
    time_step_wall_time = s.get("time_step_wall_time");
    method->load(s);
    if (!fields.empty())
      method->load_cell_fields(fields);
  }

  template <int dim>
  void
  Simulator<dim>::finish_resume()
  {
    start_wall_time -= resumed_state.get("wall_time");
    // The postprocessors first: a list that differs is named by them, before
    // the statistics columns differ.
    postprocessors.load(resumed_state);
    statistics->load(resumed_state);
    if (writer)
      writer->load(resumed_state);
  }

  // The class is instantiated in simulator.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                             \
  template void                 Simulator<dim>::setup();                  \
  template void                 Simulator<dim>::update_cell_fields();     \
  template SimulationState<dim> Simulator<dim>::state() const;            \
  template void                 Simulator<dim>::adapt_grid(const bool);   \
  template void                 Simulator<dim>::write_output(const bool); \
  template void                 Simulator<dim>::keep_failed_state();      \
  template void Simulator<dim>::stop_on_signal(const bool, const bool);   \
  template void Simulator<dim>::write_checkpoint();                       \
  template void Simulator<dim>::partition_as_after_checkpoint();          \
  template typename Checkpoint<dim>::Contents                             \
                Simulator<dim>::collect_checkpoint() const;               \
  template void Simulator<dim>::resume();                                 \
  template void Simulator<dim>::finish_resume();
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
