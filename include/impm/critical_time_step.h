#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/background_grid.h>
#include <impm/linear_elastic.h>
#include <impm/material_points.h>

#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * The time step of the explicit MPM: `CFL number` times the critical time
   * step of the chosen formula, capped by `Maximum time step`, or a `Fixed
   * time step`. Owns subsection "Time stepping".
   *
   * Implemented formula: the original one of seed 2 eq. 45,
   *   dt_cr = min over cells with material of h / sqrt(M / min_p rho_p),
   * with h the cell's smallest edge, rho_p = m_p / V_p the current particle
   * density and M the material's wave modulus (LinearElastic::wave_modulus).
   */
  template <int dim>
  class CriticalTimeStep
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);

    void
    parse_parameters(ParameterHandler &prm);

    /// The critical time step of the formula (before the CFL number).
    double
    critical_time_step(const BackgroundGrid<dim> &grid,
                       const MaterialPoints<dim> &points,
                       const LinearElastic<dim>  &material) const;

    /// The step to take: fixed, or CFL x critical, capped by the maximum.
    double
    time_step(const BackgroundGrid<dim> &grid,
              const MaterialPoints<dim> &points,
              const LinearElastic<dim>  &material) const;

    std::string scheme            = "USL";
    std::string formula           = "original";
    double      cfl_number        = 0.5;
    double      maximum_time_step = 0;
    double      fixed_time_step   = 0;
  };
} // namespace impm
