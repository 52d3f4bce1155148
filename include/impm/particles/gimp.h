#pragma once

#include <deal.II/base/point.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>

#include <array>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The uniform GIMP weighting functions (seed 1 eq. 8 and 10): the
   * particle is a box of half-length l_p in each direction, and
   *
   *   S_Ip = (1 / V_p) int chi_p N_I,  grad S_Ip = (1 / V_p) int chi_p grad N_I,
   *
   * a tensor product of the 1D function of xi = x_p - x_I,
   *   1 - (xi^2 + l^2) / (2 h l)        for |xi| < l,
   *   1 - |xi| / h                      for l <= |xi| <= h - l,
   *   (h + l - |xi|)^2 / (4 h l)        for h - l < |xi| < h + l,
   * so that a point near a face also reaches the next layer of nodes (up to
   * 3 per direction). The lattice of the 4 x 4 (x 4) nodes around each cell
   * is taken from the cell and its vertex neighbours; GIMP needs a grid
   * without hanging nodes (no Static refinement). Where a point's box
   * reaches beyond a wall the missing nodes are dropped and the weights
   * renormalized, which keeps the partition of unity (and the mass). The
   * solid cells (an obstacle, the forest's padding) are not vertex
   * neighbours of the box cells, so a node inside an obstacle is missing in
   * the same way, and its wall nodes carry the wall's condition.
   */
  template <int dim>
  class GIMPInterpolation
  {
  public:
    static constexpr unsigned int n_lattice = dim == 1 ? 4 : (dim == 2 ? 16 : 64);
    /// A point of half-length l = h / 2 (one point per cell) reaches
    /// 4 nodes per direction whenever it is off the cell centre (or when
    /// l rounds above h / 2), so every lattice node may carry a weight.
    static constexpr unsigned int max_nodes = n_lattice;

    /// The weights of one point: node k has the velocity dofs dofs[k][c].
    struct Weights
    {
      unsigned int n = 0;
      std::array<const types::global_dof_index *, max_nodes> dofs;
      std::array<double, max_nodes>                          value;
      std::array<std::array<double, dim>, max_nodes>         gradient;
    };

    /// Builds the node lattice of every locally relevant cell of @p table.
    void
    update(const CellTable<dim> &table, const BackgroundGrid<dim> &grid);

    /// The weights of a point at @p x with box half-length @p l in cell
    /// @p c of the table.
    void
    evaluate(const unsigned int c,
             const Point<dim>  &x,
             const double       l,
             Weights           &w) const;

    /// The 1D function and its derivative with respect to x_p.
    static void
    weight_1d(const double xi,
              const double h,
              const double l,
              double      &value,
              double      &derivative);

  private:
    const CellTable<dim> *table      = nullptr;
    unsigned int          generation = 0;
    static constexpr types::global_dof_index invalid =
      numbers::invalid_dof_index;
    /// lattice[c][a][component], a = sum_d (i_d + 1) 4^d, i_d in -1..2.
    std::vector<std::array<std::array<types::global_dof_index, dim>, n_lattice>>
      lattice;
  };
} // namespace impm
