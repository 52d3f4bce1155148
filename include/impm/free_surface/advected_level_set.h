#pragma once

#include <deal.II/base/mpi.h>
#include <deal.II/base/tensor.h>

#include <impm/grid/cell_table.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The free surface carried by the flow instead of being rebuilt from the
   * particles (seed 1 section 4.1): the level set equation
   *
   *   phi_t + v . grad phi = 0                                     (eq. 35)
   *
   * with third-order WENO in space (Jiang & Shu 1996 in the Hamilton-Jacobi
   * form of Jiang & Peng 2000, upwind by the sign of each velocity
   * component) and the three-stage TVD Runge-Kutta scheme of Shu & Osher in
   * time, and the reinitialisation towards a signed distance
   *
   *   d phi / d tau = sgn(phi0) (1 - |grad phi|),  phi(0) = phi0   (eq. 36)
   *
   * by forward Euler in the fictitious time tau: the first-order Godunov
   * upwind |grad phi| away from the surface and, in the cells next to it,
   * the subcell fix of Russo & Smereka (2000), which keeps the zero set of
   * phi0 where it is to second order in h for one call.
   *
   * Only the first-order accuracy of the fix remains over many calls: each
   * call recomputes D from the previous call's first-order result, and the
   * surface drifts by O(h^2) per call. In the rotation test
   * (tests/advected_level_set.cc, 128^2 cells, 1609 steps) one call every
   * step moves the circle's surface by a mean 1.06 cells (area +10%), one
   * call every 5 steps by 0.095 cells (area +0.3%). Call reinitialize()
   * every few steps rather than every step.
   *
   * phi lives at the cell centres of a CellTable, one entry per table cell.
   * The stencils assume a uniform grid (check_uniform()). The WENO stencil
   * of a cell reaches two cells each way but p4est provides one ghost layer:
   * each cell's one-sided differences across its 2 dim faces go to the
   * ghosts, and a cell's derivative is built from its own differences and
   * those of its face neighbours. Every value is computed by the cell's
   * owner from the same values whatever the partition, so phi is identical
   * (bit for bit) on any number of ranks.
   *
   * At the boundary of the domain phi is extended by constant
   * extrapolation (the differences across a boundary face are zero).
   *
   * The neighbour lists are cached for the table's address, generation and
   * size (the ghost exchange is the table's); the work arrays are kept between
   * calls.
   */
  template <int dim>
  class AdvectedLevelSet
  {
  public:
    /// Throws InputError unless every face of every locally owned cell is
    /// between two cells of the same size or on the boundary. Collective.
    static void
    check_uniform(const CellTable<dim> &table);

    /**
     * Advances phi by eq. 35 over @p dt, in the fewest equal sub-steps with
     * dt_sub sum_d |v_d| / h_d <= cfl in every cell. @p velocity is read at
     * the locally owned cells; @p phi must be valid at owned and ghost
     * cells and is so on return. Throws RunFailure for a non-finite
     * velocity. Collective.
     */
    void
    advect(const CellTable<dim>              &table,
           const std::vector<Tensor<1, dim>> &velocity,
           const double                       dt,
           std::vector<double>               &phi) const;

    /**
     * @p n_iterations forward Euler steps of eq. 36 with dtau = 0.5 h_min,
     * phi0 being @p phi on entry. @p phi must be valid at owned and ghost
     * cells and is so on return. Collective.
     */
    void
    reinitialize(const CellTable<dim> &table,
                 std::vector<double>  &phi,
                 const unsigned int    n_iterations) const;

    /// The largest sum_d |v_d| dt_sub / h_d of a sub-step of advect().
    static constexpr double cfl = 0.5;

    /// The fictitious time step of reinitialize() in units of h_min.
    static constexpr double dtau_over_h = 0.5;

  private:
    /// Rebuilds the neighbour lists when @p table changed. Collective.
    void
    update_cache(const CellTable<dim> &table) const;

    mutable const CellTable<dim> *cached_table      = nullptr;
    mutable unsigned int          cached_generation = 0;
    mutable unsigned int          cached_n_cells    = 0;
    /// Per cell c and direction d: the lower (neighbors[2 (c dim + d)]) and
    /// upper face neighbour, -1 at the boundary.
    mutable std::vector<int> neighbors;
    /// Per cell c and direction d: 1 / h_d (index c dim + d).
    mutable std::vector<double> inverse_h;
    /// The smallest cell edge over all ranks.
    mutable double h_min = 0;

    /// Work arrays: the differences across the 2 dim faces (index
    /// 2 (c dim + d) + upper), phi at the start of the step, and
    /// (reinitialisation) the previous iterate, the Russo-Smereka distance
    /// and the flag of the cells next to the surface.
    mutable std::vector<double>        differences;
    mutable std::vector<double>        phi_start;
    mutable std::vector<double>        phi_previous;
    mutable std::vector<double>        subcell_distance;
    mutable std::vector<unsigned char> next_to_surface;
  };
} // namespace impm
