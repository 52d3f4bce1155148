#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/grid/background_grid.h>
#include <impm/critical_time_step/critical_time_step.h>
#include <impm/materials/bodies.h>
#include <impm/materials/linear_elastic.h>
#include <impm/particles/material_points.h>

#include <ostream>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * `Mode = stability analysis` (seed 2 section 5.1-5.2): one material point
   * per cell at given parent coordinates; one point's xi is swept, and for
   * each position the exact critical time step of the whole layout is
   * compared with the formulas.
   *
   * Exact: the moving-mesh stiffness K = sum_p B^T D B V_p (eq. 35-37) and
   * the lumped mass M (eq. 39-40) over the grid's degrees of freedom, with
   * those removed that a `fixed` (or `no slip`/`free slip`) boundary
   * constrains or that carry no mass; for MUSL the equivalent stiffness
   * K_eq = N** N*^T K (eq. 55-57). lambda_max of K phi = lambda M phi
   * (LAPACK) gives dt = 2 / sqrt(lambda_max) (eq. 23). The formulas are
   * those of CriticalTimeStep, evaluated on the same points, so the columns
   * test the code the simulations use. stability.csv has one row per sweep
   * point: xi,R_exact,R_original,R_one_cell,R_two_cell, each R that time
   * step divided by the original formula's (eq. 74).
   */
  template <int dim>
  class StabilityAnalysis
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);

    void
    parse_parameters(ParameterHandler &prm);

    /// Runs the sweep on @p grid (set up, one MPI rank) and writes
    /// @p output_directory/stability.csv.
    void
    run(const BackgroundGrid<dim> &grid,
        const Bodies<dim>         &bodies,
        const std::string         &output_directory,
        std::ostream              &progress_stream) const;

    /// The exact critical time step of the points of @p points (eq. 23,
    /// 26): the moving-mesh system of USL, or of MUSL when @p musl.
    static double
    exact_critical_time_step(const BackgroundGrid<dim> &grid,
                             const MaterialPoints<dim> &points,
                             const LinearElastic<dim>  &material,
                             const bool                 musl);

    bool                musl = false;
    std::vector<double> parent_coordinates;
    unsigned int        swept_particle      = 0;
    double              sweep_from          = -0.99;
    double              sweep_to            = 0.99;
    unsigned int        sweep_points        = 199;
    bool                fully_reconstructed = true;
  };
} // namespace impm
