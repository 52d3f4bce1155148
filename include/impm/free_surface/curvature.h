#pragma once

#include <impm/grid/cell_table.h>
#include <impm/free_surface/level_set.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The mean curvature of the free surface (seed 1 section 4.2): at every
   * cell next to the surface (a face neighbour, or air behind a free/open
   * box face, of the other type) the quadratic
   *
   *   phi~(x) = a_0 + sum_d a_d x_d + sum_{d<=e} a_de x_d x_e      (eq. 39)
   *
   * is fitted by least squares to phi at the centres of the cell and its
   * vertex neighbours (the 3 x 3 (x 3) stencil on a uniform grid), and
   *
   *   kappa = div (grad phi~ / |grad phi~|)                        (eq. 37-38)
   *         = (|q|^2 tr H - q.H.q) / |q|^3,   q = grad phi~, H = its Hessian,
   *
   * is evaluated at the cell centre: the curvature of the level line of
   * phi through the centre. At the surface crossing between a fluid cell F
   * and an air cell A, theta of the way from F (eq. 40), it is interpolated
   * linearly, kappa_fs = (1 - theta) kappa_F + theta kappa_A, which is
   * second order (the curvature of one centre alone would be off by
   * theta h / R^2, and so would the fitted quadratic at the crossing, whose
   * Hessian is that of the centre). kappa > 0 for a convex drop (phi < 0
   * inside).
   *
   * |kappa| is limited to (dim - 1) / h, the curvature of a sphere of one
   * cell's radius: thinner sheets and droplets are not resolved (there
   * grad phi~ -> 0 and eq. 38 diverges).
   *
   * At the box walls the stencil is completed by its mirror image (zero
   * normal derivative of phi: a contact angle of 90 degrees), so that every
   * fit has the full 3^dim points.
   */
  template <int dim>
  class Curvature
  {
  public:
    /// Fits the cells next to the surface on the owned cells of @p table
    /// and copies the fits to the ghosts; collective.
    void
    compute(const CellTable<dim> &table, const LevelSet<dim> &level_set);

    /// kappa_fs at the crossing theta of the way from fluid cell
    /// @p fluid_cell to air cell @p air_cell (-1: air behind a box face,
    /// kappa of the fluid cell).
    double
    at_crossing(const unsigned int fluid_cell,
                const int          air_cell,
                const double       theta) const
    {
      return air_cell < 0
               ? kappa[fluid_cell]
               : (1 - theta) * kappa[fluid_cell] + theta * kappa[air_cell];
    }

    /// kappa at the centres of the cells next to the surface (owned and
    /// ghost), 0 elsewhere.
    std::vector<double> kappa;
  };
} // namespace impm
