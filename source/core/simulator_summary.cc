// Simulator: the summary at the end of a run.
#include <deal.II/base/mpi.h>

#include <impm/core/simulator.h>

#include <iomanip>

namespace impm
{
  template <int dim>
  void
  Simulator<dim>::print_summary() const
  {
    const bool root = Utilities::MPI::this_mpi_process(communicator) == 0;
    const TimeControl &time = *time_control;
    const unsigned long long stopped =
      Utilities::MPI::sum(points.n_stopped_at_obstacle, communicator);
    if (root)
      {
        const double rate = particle_steps /
                            std::max(stepping_wall_time, 1e-300) /
                            Utilities::MPI::n_mpi_processes(communicator);
        progress_stream << "impm: done, " << time.step << " steps in "
                        << format_seconds(stepping_wall_time) << " ("
                        << std::setprecision(4) << rate / 1e6
                        << " million particle-steps/s per core)";
        if (time.largest_dt > 0)
          progress_stream << ", dt from " << std::setprecision(3)
                          << time.smallest_dt << " to " << time.largest_dt
                          << " s";
        if (method->uses_critical_time_step())
          progress_stream << ", " << std::setprecision(2)
                          << 100 * time_step_wall_time /
                               std::max(stepping_wall_time, 1e-300)
                          << "% of it in the critical time step";
        if (adaptive.n_adaptations > 0)
          progress_stream << ", grid adapted or repartitioned "
                          << adaptive.n_adaptations << " times ("
                          << adaptive.n_split << " points split, "
                          << adaptive.n_merged << " merged away; "
                          << grid.n_box_cells
                          << " cells at the end)";
        if (points.n_injected() > 0)
          progress_stream << ", " << points.n_injected()
                          << " material points injected through inflow "
                             "faces";
        if (points.n_removed() > 0)
          progress_stream << ", " << points.n_removed()
                          << " material points left through open boundaries";
        if (stopped > 0)
          progress_stream << ", " << stopped
                          << " times a material point was stopped at the "
                             "obstacle's wall";
        progress_stream << std::endl;
      }
    method->print_summary(progress_stream, time.step, stepping_wall_time);
    if (root && checkpoint.n_written > 0)
      progress_stream << "impm: " << checkpoint.n_written
                      << " checkpoints written to "
                      << parameters.output_directory << "/checkpoint, the last "
                      << std::setprecision(3) << checkpoint.last_size / 1e6
                      << " MB in " << format_seconds(checkpoint.last_write_time)
                      << std::endl;
    print_partition();
    // Where the time went (collective: min, mean and max over the ranks).
    timer.print_wall_time_statistics(communicator);
  }

  template <int dim>
  void
  Simulator<dim>::print_partition() const
  {
    // What the ranks own and what they hold of their neighbours' at the end:
    // the ghost cells and ghost nodes are what the exchanges of the step move
    // (doc/performance.md, "Weak scaling and a model of many ranks").
    const unsigned int n_ranks = Utilities::MPI::n_mpi_processes(communicator);
    if (n_ranks == 1)
      return;
    unsigned long long owned_cells = 0, ghost_cells = 0;
    for (const auto &cell : grid.get_triangulation().active_cell_iterators())
      if (cell->is_locally_owned())
        ++owned_cells;
      else if (cell->is_ghost())
        ++ghost_cells;
    const unsigned long long owned_nodes =
      grid.locally_owned_dofs.n_elements() / dim;
    const unsigned long long ghost_nodes =
      grid.locally_relevant_dofs.n_elements() / dim - owned_nodes;
    const std::vector<unsigned long long> local = {
      owned_cells,
      ghost_cells,
      owned_nodes,
      ghost_nodes,
      points.handler.n_locally_owned_particles()};
    std::vector<unsigned long long> most(local.size()), least(local.size());
    Utilities::MPI::max(local, communicator, most);
    Utilities::MPI::min(local, communicator, least);
    if (Utilities::MPI::this_mpi_process(communicator) == 0)
      {
        const char *names[] = {
          "owned cells", "ghost cells", "owned nodes", "ghost nodes", "points"};
        progress_stream << "impm: per rank (min - max over " << n_ranks
                        << " ranks):";
        for (unsigned int i = 0; i < local.size(); ++i)
          progress_stream << (i == 0 ? " " : ", ") << least[i] << " - "
                          << most[i] << " " << names[i];
        progress_stream << std::endl;
      }
  }

#define IMPM_INSTANTIATE(dim) \
  template void Simulator<dim>::print_partition() const; \
  template void Simulator<dim>::print_summary() const;
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
