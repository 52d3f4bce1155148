#pragma once

#include <deal.II/base/conditional_ostream.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/timer.h>
#include <deal.II/base/tensor.h>

#include <impm/grid/adaptive_refinement.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/checkpoint/checkpoint.h>
#include <impm/critical_time_step/critical_time_step.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/methods/impm/incompressible_mpm.h>
#include <impm/free_surface/level_set.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/materials/linear_elastic.h>
#include <impm/particles/material_points.h>
#include <impm/postprocess/output_writer.h>
#include <impm/postprocess/postprocessors.h>
#include <impm/critical_time_step/stability_analysis.h>

#include <limits>
#include <memory>
#include <ostream>
#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * A whole run: owns the top-level parameters (Dimension, Method, Mode, End
   * time, Output directory, Gravity) and every module, and drives the time
   * loop of DESIGN.md. Construction parses and checks all parameters
   * (InputError); run() sets up, steps and writes output (RunFailure,
   * OutputError).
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

    /// Appends one statistics row (and VTU files) for the present state.
    void
    write_output();

    /// The solution method (INTERFACE.md `Method`).
    enum class Method
    {
      explicit_mpm, ///< explicit MPM for solids
      iMPM,         ///< incompressible MPM (seed 1 sections 3-6)
      WCMPM         ///< weakly compressible MPM (seed 1 section 2)
    };
    Method method = Method::explicit_mpm;

    BackgroundGrid<dim>               grid;
    LinearElastic<dim>                material;
    NewtonianFluid<dim>               fluid;
    /// WCMPM: the linear elastic stand-in with the wave modulus rho c^2 of
    /// the equation of state, for the explicit critical time step.
    LinearElastic<dim>                acoustic;
    MaterialPoints<dim>               points;
    CriticalTimeStep<dim>             time_stepping;
    Postprocessors<dim>               postprocessors;
    StabilityAnalysis<dim>            stability_analysis;
    bool                              stability_analysis_mode = false;
    Tensor<1, dim>                    gravity;
    std::unique_ptr<ExplicitMPM<dim>> mpm;
    /// Fluids: the cell-centred fields (level set, cell types, pressure).
    CellTable<dim>                          cells;
    LevelSet<dim>                           level_set;
    std::unique_ptr<IncompressibleMPM<dim>> impm;
    GIMPInterpolation<dim>                  gimp;
    /// WCMPM: the mean particle pressure per cell, for output.
    std::vector<double>                     cell_pressure;
    /// Steps limited by each TimeStepLimit (iMPM).
    std::array<unsigned long long, 5>       limit_counts{};
    std::unique_ptr<StatisticsFile>   statistics;
    /// Subsection Checkpoint: writes checkpoints, resumes from one.
    Checkpoint<dim>                   checkpoint;
    /// Declared after the points and cell fields it moves along.
    AdaptiveRefinement<dim>           adaptive;
    /// The wall time per phase of the run, printed at its end (rank 0).
    ConditionalOStream                timer_stream;
    TimerOutput                       timer;

    double             end_time = 1;
    std::string        output_directory;
    double             time = 0;
    double             dt   = 0;
    unsigned long long step = 0;
    /// Wall time of the time loop alone (set-up excluded), seconds.
    double             stepping_wall_time = 0;
    unsigned long long particle_steps     = 0;
    /// The smallest and largest step taken (the last, cut to End time,
    /// not counted).
    double smallest_dt = std::numeric_limits<double>::infinity();
    double largest_dt  = 0;
    /// Wall time spent evaluating the critical time step formula.
    double time_step_wall_time = 0;
    /// The time of the next statistics row and output frame.
    double next_output = 0;

  private:
    // Saves and restores the output writer and the wall-time origin.
    friend class Checkpoint<dim>;

    /// The free surface and cell pressure of the present state (fluids).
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
    /// The edge of the smallest cell the grid can have.
    double
    finest_cell_size() const;
    SimulationState<dim>
    state() const;

    MPI_Comm                           communicator;
    std::ostream                      &progress_stream;
    std::unique_ptr<OutputWriter<dim>> writer;
    double                             start_wall_time = 0;
    bool                               is_set_up       = false;
  };
} // namespace impm
