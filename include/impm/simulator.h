#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/tensor.h>

#include <impm/background_grid.h>
#include <impm/critical_time_step.h>
#include <impm/explicit_mpm.h>
#include <impm/linear_elastic.h>
#include <impm/material_points.h>
#include <impm/output_writer.h>
#include <impm/postprocessors.h>
#include <impm/stability_analysis.h>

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

    BackgroundGrid<dim>               grid;
    LinearElastic<dim>                material;
    MaterialPoints<dim>               points;
    CriticalTimeStep<dim>             time_stepping;
    Postprocessors<dim>               postprocessors;
    StabilityAnalysis<dim>            stability_analysis;
    bool                              stability_analysis_mode = false;
    Tensor<1, dim>                    gravity;
    std::unique_ptr<ExplicitMPM<dim>> mpm;
    std::unique_ptr<StatisticsFile>   statistics;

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

  private:
    MPI_Comm                           communicator;
    std::ostream                      &progress_stream;
    std::unique_ptr<OutputWriter<dim>> writer;
    double                             start_wall_time = 0;
    bool                               is_set_up       = false;
  };
} // namespace impm
