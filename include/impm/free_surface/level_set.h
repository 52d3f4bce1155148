#pragma once

#include <impm/grid/cell_table.h>
#include <impm/particles/material_points.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /// What a cell of the cell-centred field is (seed 1 section 4.1, 4.3).
  enum class CellType : unsigned char
  {
    air   = 0,
    fluid = 1
  };

  /**
   * The free surface from the particles (seed 1 section 4.1): a signed
   * distance phi at the cell centres, negative in the fluid.
   *
   * Eq. 33-34 take phi_C = min_p (|x_C - x_p| - r) with a sphere radius r
   * large enough to cover a cell, which leaves the surface r minus half a
   * particle spacing outside the fluid. impm builds the same covering
   * surface, then takes it back to where the fluid is (a morphological
   * closing, exact for a flat surface at any position):
   *
   * 1. the distance d_C from each cell centre to the union of the particle
   *    domains (boxes of half-length l_p = V_p^{1/dim} / 2, GIMP's eq. 10),
   *    over the particles of the cell and of its vertex neighbours;
   * 2. the covering set {d < r} with r = half the finest cell edge (eq. 33-34
   * with the particle domain in place of its centre): psi = d - r outside it;
   *    inside, psi by the fast sweeping method's upwind (Godunov) update of
   *    |grad psi| = 1, swept from the outside inwards over a band of cells
   *    (gaps narrower than 2 r are closed);
   * 3. phi = psi + r.
   *
   * Cells with phi < 0 are fluid, the others air; cells outside the box are
   * solid or air by the boundary type (PressurePoissonProblem).
   */
  template <int dim>
  class LevelSet
  {
  public:
    /// Computes phi and the cell types on the cells of @p table (which
    /// must be up to date); collective.
    void
    compute(const CellTable<dim> &table, MaterialPoints<dim> &points);

    /// True for a fluid cell none of whose face neighbours is air: the
    /// cells "below the first" that the surface terms do not touch.
    bool
    interior_fluid(const CellTable<dim> &table, const unsigned int c) const
    {
      if (type[c] != CellType::fluid)
        return false;
      for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
        if (f->neighbor >= 0 && type[f->neighbor] != CellType::fluid)
          return false;
      return true;
    }

    /**
     * The cells within three layers of vertex neighbours of the cells with
     * points (locally owned and ghost ones, increasing), and the distance d
     * in the first layer (step 1 of compute(); collective): every cell whose
     * phi compute() sets from the points, and the neighbours the surface
     * terms read. Fluid cells lie in the first layer, the air cells next to
     * them in the second, the stencils of the curvature and of the
     * velocity extrapolation in the third. Outside, phi = 3 times the
     * finest cell edge and the type is air, and the per-step loops of iMPM
     * visit these cells only (doc/performance.md: empty space costs nothing).
     */
    void
    update_region(const CellTable<dim> &table, MaterialPoints<dim> &points);
    std::vector<unsigned int> region;
    /// The locally owned cells of the region (increasing): the cells this
    /// rank assembles, sums and writes.
    std::vector<unsigned int> owned_region;

    /// phi at the cell centres (owned and ghost cells).
    std::vector<double>   phi;
    std::vector<CellType> type;

    /// Calls of compute(), and the cell updates of the distance d and of
    /// the depth u they made (each to the fixed point).
    unsigned long long n_computes = 0, n_distance_updates = 0,
                       n_depth_updates = 0;

  private:
    /// Lowers @p f at the candidate cells to f = min(f, update(k)) until
    /// nothing changes on any rank (collective), the ghosts included;
    /// returns the number of updates made here.
    template <typename Update>
    unsigned long long
    solve_to_fixed_point(const CellTable<dim> &table,
                         std::vector<double>  &f,
                         const Update         &update);

    /// The distance d and the depth u of compute(), the layer numbers of
    /// update_region() (scratch, reset on the last region only), and the
    /// grid generation each was last filled for.
    std::vector<double>        d, u;
    std::vector<unsigned char> layer;
    /// The cells solve_to_fixed_point() may update (1) and those in its
    /// queue (2); 0 elsewhere between calls.
    std::vector<unsigned char> candidate;
    std::vector<unsigned int>  scratch_queue;
    /// A point's domain, the box the level set measures distances to
    /// (doc/incompressible_mpm.md, "Free surface"): centre, half-length.
    struct PointDomain
    {
      Point<dim> centre;
      double     half_length;
    };
    /// The domains of the points in the ghost cells (update_region(), from
    /// CellTable::exchange_bytes_to_ghosts): those of ghost cell k are the
    /// bytes ghost_domains[ghost_domain_start[k] .. ghost_domain_start[k+1]).
    std::vector<std::size_t> ghost_domain_start;
    std::vector<char>        ghost_domains;
    unsigned int               region_generation = ~0u;
    unsigned int               fill_generation   = ~0u;
    /// Half the finest cell edge over all ranks, for the table generation
    /// r_generation.
    double       r_min        = 0;
    unsigned int r_generation = ~0u;
  };
} // namespace impm
