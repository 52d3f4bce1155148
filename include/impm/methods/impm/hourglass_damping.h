#pragma once

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>

#include <array>

namespace impm
{
  using namespace dealii;

  /**
   * Hourglass damping of the nodal velocity (seed 1 section 5.2): the
   * velocity modes of a cell whose gradient vanishes at the cell centre are
   * invisible to the cell-centred divergence of the pressure Poisson
   * problem. Per velocity component they are the products of two or more
   * of the cell's linear functions, Gamma_S(v) = prod_{d in S} (+-1) over
   * the vertices (the +-1 vectors of eq. 52): 1 per component in 2D (2 in
   * all), 4 per component in 3D (12 in all). Eq. 53 removes them,
   *
   *   v <- v - alpha_h sum_k (Gamma_k^T v) Gamma_k,
   *
   * cell by cell; a node shared by several cells takes the mean of their
   * corrections, so a pure hourglass field is damped by the factor
   * 1 - 2^dim alpha_h everywhere and linear fields are left untouched.
   */
  template <int dim>
  class HourglassDamping
  {
  public:
    static constexpr unsigned int n_vertices = 1u << dim;
    /// Modes per velocity component: 1 in 2D, 4 in 3D.
    static constexpr unsigned int n_modes = dim == 1 ? 0 : (dim == 2 ? 1 : 4);

    HourglassDamping();

    /// Gamma of mode @p k at vertex @p v.
    double
    mode(const unsigned int k, const unsigned int v) const
    {
      return modes[k][v];
    }

    /// Damps @p velocity (ghosted, owned values changed, ghosts updated) on
    /// @p cells, the locally owned cells that hold material points
    /// (MaterialPoints::occupied_cells(), indices of @p table). The velocity
    /// conditions are for the caller to apply afterwards.
    void
    apply(const BackgroundGrid<dim>                  &grid,
          const CellTable<dim>                       &table,
          const std::vector<unsigned int>            &cells,
          LinearAlgebra::distributed::Vector<double> &velocity) const;

    double alpha = 0.05;

  private:
    std::array<std::array<double, n_vertices>, (n_modes > 0 ? n_modes : 1)>
                                                       modes;
    mutable LinearAlgebra::distributed::Vector<double> correction, count;
  };
} // namespace impm
