#pragma once

#include <deal.II/base/conditional_ostream.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/timer.h>

#include <impm/checkpoint/checkpoint.h>
#include <impm/core/body_force.h>
#include <impm/core/parameters.h>
#include <impm/core/time_control.h>
#include <impm/critical_time_step/critical_time_step.h>
#include <impm/critical_time_step/stability_analysis.h>
#include <impm/free_surface/level_set.h>
#include <impm/grid/adaptive_refinement.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/materials/bodies.h>
#include <impm/methods/interface.h>
#include <impm/particles/gimp.h>
#include <impm/particles/material_points.h>
#include <impm/postprocess/output_writer.h>
#include <impm/postprocess/postprocessors.h>
#include <impm/postprocess/statistics_file.h>

#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * A whole run: the wiring of the modules and the time loop
   * (doc/architecture.md). Construction parses and checks all parameters
   * (InputError); run() sets up, steps and writes output (RunFailure,
   * OutputError). One class over three files: simulator.cc (parameters and
   * the loop), simulator_setup.cc (set-up, grid adaptation, output,
   * checkpoints), simulator_summary.cc (the run summary).
   */
  template <int dim>
  class Simulator
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);

    /// @p input_directory: folder of the parameter file (relative names).
    Simulator(ParameterHandler  &prm,
              const std::string &input_directory,
              MPI_Comm           communicator,
              std::ostream      &progress_stream);

    /// Set-up: grid, dofs, material points, nodal fields, postprocessors.
    void
    setup();

    /// The time loop to End time (calls setup() when needed).
    void
    run();

    /**
     * @name Access to the modules of a set-up run, for the unit tests in
     * tests/ that drive one module by hand (as ASPECT's SimulatorAccess
     * gives its plugins). The run itself never goes through these.
     */
    /// @{
    BackgroundGrid<dim> &
    get_grid()
    {
      return grid;
    }
    MaterialPoints<dim> &
    get_points()
    {
      return points;
    }
    CellTable<dim> &
    get_cells()
    {
      return cells;
    }
    Methods::Interface<dim> &
    get_method()
    {
      return *method;
    }
    const Tensor<1, dim> &
    get_gravity() const
    {
      return body_force.gravity();
    }
    const TimeControl &
    get_time_control() const
    {
      return *time_control;
    }
    const StatisticsFile &
    get_statistics() const
    {
      return *statistics;
    }
    /// @}

  private:
    /// The checks that involve more than one module (InputError): before
    /// the modules parse theirs (the method and the material model), and
    /// after.
    void
    check_method_and_model(ParameterHandler &prm) const;
    void
    check_parameter_combinations(ParameterHandler &prm) const;

    /// The verbs of the time loop.
    void
    take_step();
    /// @p whole: a last state's output (a failed or stopped run), with a
    /// grid frame as the end time's (OutputWriter::writes_grid_frame).
    void
    write_output(const bool whole = false);
    /// After a RunFailure: the present state as the last output, the state
    /// at the start of the failed step as a checkpoint.
    void
    keep_failed_state();
    void
    write_checkpoint();
    /// After a stop signal (StopSignal): the present state as the last
    /// output and, with checkpoints on, a checkpoint (each unless this
    /// step wrote it already), then a RunFailure that says so.
    void
    stop_on_signal(const bool output_written, const bool checkpoint_written);
    void
    print_summary() const;
    /// On more than one rank: the owned and ghost cells and nodes and the
    /// points per rank, their least and largest.
    void
    print_partition() const;

    /// The cell fields of the present state (fluids).
    void
    update_cell_fields();
    /**
     * Adapts the grid to the present state (when Grid/Adaptive refinement
     * is enabled) and repartitions it (on more than one rank, when the
     * points are out of balance or the grid changed), then rebuilds the
     * nodal and cell fields. At the set-up (@p initial), the points are
     * seeded again on the refined grid instead of being split.
     */
    void
    adapt_grid(const bool initial);
    /**
     * On more than one rank: repartitions by the points' cell weights
     * whatever the balance, after a checkpoint was written and after one
     * was read. p4est distributes a loaded forest anew, not by the
     * points, so without this a resumed run would be split otherwise than
     * the one that wrote the checkpoint and repartition at other steps;
     * with it, both go on from the same partition (doc/checkpoint.md).
     */
    void
    partition_as_after_checkpoint();
    SimulationState<dim>
    state() const;

    /// Checkpoints: every component's state by name, and the reverse.
    typename Checkpoint<dim>::Contents
    collect_checkpoint() const;
    /// Reads the newest checkpoint into the grid, points and cell fields
    /// (instead of seeding); the output's part waits for finish_resume().
    void
    resume();
    void
    finish_resume();

    MPI_Comm       communicator;
    std::ostream  &progress_stream;
    RunParameters<dim> parameters;
    BodyForce<dim>     body_force;

    BackgroundGrid<dim>                 grid;
    /// The bodies and their material models (body 0 the only one of a
    /// fluid method).
    Bodies<dim> bodies;
    MaterialPoints<dim>                 points;
    CriticalTimeStep<dim>               time_stepping;
    Postprocessors<dim>                 postprocessors;
    StabilityAnalysis<dim>              stability_analysis;
    /// Cell fields: the cell table, the level set (fluids), the GIMP node
    /// lattice.
    CellTable<dim>         cells;
    LevelSet<dim>          level_set;
    GIMPInterpolation<dim> gimp;
    Checkpoint<dim>        checkpoint;
    /// Declared after the points and cell fields it moves along.
    AdaptiveRefinement<dim> adaptive;
    /// The wall time per phase of the run, printed at its end (rank 0).
    ConditionalOStream timer_stream;
    TimerOutput        timer;
    std::unique_ptr<Methods::Interface<dim>> method;

    std::optional<TimeControl>         time_control;
    std::unique_ptr<StatisticsFile>    statistics;
    std::unique_ptr<OutputWriter<dim>> writer;

    /// Wall times (s): the run's start, the time loop alone (set-up
    /// excluded; a resumed run counts the steps before it), the critical
    /// time step formula.
    double             start_wall_time     = 0;
    double             loop_start          = 0;
    double             stepping_wall_time  = 0;
    double             time_step_wall_time = 0;
    unsigned long long particle_steps      = 0;
    bool               is_set_up           = false;
    /// The state at the start of the present step, with Checkpoint/Interval
    /// > 0: what a failed step writes (with the points' backup).
    std::optional<typename Checkpoint<dim>::Contents> failure_snapshot;
    /// What resume() read and finish_resume() applies.
    SavedState resumed_state;
  };
} // namespace impm
