#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/free_surface/level_set.h>
#include <impm/particles/material_points.h>

#include <boost/signals2/connection.hpp>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * Adaptive refinement of the background grid (doc/parameters.md, `Grid/Adaptive
   * refinement`) and the load balance of the ranks.
   *
   * Every `Interval` steps, a cell is refined (one level per call, up to
   * `Maximum level` above the coarse Cell size) when its centre lies within
   * `Band width` cells *of its own size* of the free surface (criterion
   * `free surface`: the cells on either side of a fluid-air crossing) or of
   * material (criterion `material`: the cells holding points), and
   * coarsened (down to `Minimum level`, which may be below the Cell size:
   * coarse air and deep water) when it lies beyond Band width + 1 cells of
   * its parent's size; the extra parent cell is the hysteresis that keeps a cell from
   * being refined and coarsened in turn. The distance is the shortest path
   * from centre to centre through cells that share a vertex. p4est keeps
   * the 2:1 balance and repartitions the cells weighted by cell_weight().
   *
   * The points move with their cells (ParticleHandler's transfer). Since a
   * point keeps its volume, the points of a refined cell are too few for
   * the fine cells and those of a coarsened one too many: after each
   * adaptation, a point whose volume is more than 0.6 x 2^dim times the
   * regular volume of its cell (cell volume / Particles per cell^dim) is
   * split into 2^dim points at +-1/4 of its spacing V^(1/dim), each with
   * 1/2^dim of its mass and volume and its velocity and stress (mass,
   * momentum and the first moment of mass kept exactly); points below
   * 1.5 / 2^dim of it that lie in the same one of the cell's regular
   * seeding slots are merged into one at their centre of mass with the
   * summed mass, volume and momentum and the mass-averaged stress and strain
   * (mass and momentum kept to round-off; kinetic energy is lost only by
   * the velocity differences within a slot).
   *
   * With `obstacle` in the Criterion as well, the obstacle's staircase is
   * that of the finest cells near it (Obstacle, BackgroundGrid::
   * obstacle_level()): the box cells within one finest cell of it are
   * refined to Maximum level at the set-up and never coarsened, whatever
   * the surface does.
   *
   * Cell-centred fields registered with transfer() are carried along: a
   * refined cell's value goes to its children, a coarsened family's mean to
   * the parent.
   */
  template <int dim>
  class AdaptiveRefinement
  {
  public:
    enum class Criterion
    {
      free_surface,
      material
    };

    AdaptiveRefinement() = default;
    ~AdaptiveRefinement();
    AdaptiveRefinement(const AdaptiveRefinement &) = delete;
    AdaptiveRefinement &
    operator=(const AdaptiveRefinement &) = delete;

    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Grid/Adaptive refinement.
    void
    parse_parameters(ParameterHandler &prm);

    bool         enabled       = false;
    unsigned int maximum_level = 2;
    /// May be negative: cells coarser than Cell size (coarsest_level()).
    int          minimum_level = 0;
    Criterion    criterion     = Criterion::free_surface;
    /// Criterion also names `obstacle`: a fine staircase, kept fine.
    bool         refines_obstacle = false;
    double       band_width    = 3;
    unsigned int interval      = 5;

    /// The edge of the smallest cell @p grid can have: its static levels,
    /// or the adaptive maximum level when that is finer.
    double
    finest_cell_size(const BackgroundGrid<dim> &grid) const
    {
      const unsigned int levels =
        std::max(grid.static_refinement_levels, enabled ? maximum_level : 0u);
      return grid.cell_size / (1u << levels);
    }

    /// The level the cells away from the surface coarsen to: Minimum
    /// level, at most down to the forest's trees.
    int
    coarsest_level(const BackgroundGrid<dim> &grid) const
    {
      return std::max(minimum_level, -static_cast<int>(grid.base_level));
    }

    /**
     * On more than one rank, before the points are seeded: repartitions the
     * cells of @p grid by cell_weight() of the points they will get
     * (MaterialPoints::expected_points()), so that each rank seeds its own
     * share instead of handing half its points to another (a transfer of
     * 3.3 us per point that doubled the peak memory; doc/performance.md,
     * "Weak scaling").
     */
    void
    partition_for_seeding(BackgroundGrid<dim>       &grid,
                          const MaterialPoints<dim> &points) const;

    /// Connects the partition weights (points per cell) to the
    /// triangulation of @p grid; call once the points are seeded.
    void
    initialize(BackgroundGrid<dim> &grid, MaterialPoints<dim> &points);

    /**
     * Sets the refine and coarsen flags from the present free surface
     * (@p level_set, used with criterion `free surface`) or material, on
     * the cells of @p table (up to date). Returns whether the adaptation
     * is needed: whether the surface (or material) has come within half
     * the band of a cell not yet refined, on any rank; the other flags
     * wait for that; with @p initial (the set-up), a flag to coarsen below
     * Cell size makes it needed too. Collective.
     */
    bool
    flag_cells(const BackgroundGrid<dim> &grid,
               const CellTable<dim>      &table,
               const LevelSet<dim>       &level_set,
               MaterialPoints<dim>       &points,
               const bool                 initial = false);

    /**
     * Executes the flags (which may be none: then only repartitions), with
     * the points and the registered cell fields moved along, refines the
     * solid cells that became coarser than a box cell they touch
     * (BackgroundGrid::refine_solid_cells(), with @p table), and rebuilds
     * the dofs. The caller rebuilds the nodal vectors.
     */
    void
    execute(BackgroundGrid<dim> &grid,
            CellTable<dim>      &table,
            MaterialPoints<dim> &points);

    /**
     * Splits the points that are too large for their cell and merges those
     * that are too small (see the class documentation), then sorts them
     * into cells. Returns the number of points split and merged away on
     * this rank. Collective.
     */
    std::pair<unsigned int, unsigned int>
    split_and_merge(const BackgroundGrid<dim> &grid,
                    CellTable<dim>            &table,
                    MaterialPoints<dim>       &points,
                    const double               time);

    /// The largest summed cell weight of a rank over the mean (1 =
    /// balanced).
    double
    imbalance(const BackgroundGrid<dim> &grid,
              const MaterialPoints<dim> &points) const;

    /**
     * The partition weight of a cell holding @p n points: 1 for its storage
     * and the loops over all cells, 10 per point for P2G, G2P and the sort
     * (a point costs about ten times an empty cell in the 2D dam break; the
     * same ratio as deal.II's step-68).
     */
    static unsigned int
    cell_weight(const unsigned int n)
    {
      return 1 + 10 * n;
    }

    /// Cell-centred fields (indexed by active cell index) to carry along.
    std::vector<std::vector<double> *> transferred_fields;

    /// Statistics: adaptations, points split and merged away (all ranks).
    unsigned int       n_adaptations = 0;
    unsigned long long n_split = 0, n_merged = 0;

  private:
    /// Distance (m) from each cell centre to the nearest seed cell centre.
    std::vector<double>         distance;
    boost::signals2::connection weight_connection;
  };
} // namespace impm
