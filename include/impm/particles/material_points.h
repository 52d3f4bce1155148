#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>

#include <deal.II/particles/particle_handler.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/particles/particle_properties.h>

#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The material points: a Particles::ParticleHandler with the property
   * layout of ParticleProperties, the seeding (regular reference positions in
   * the Region, or a Particle file) and the removal of points that leave the
   * box.
   */
  template <int dim>
  class MaterialPoints
  {
  public:
    using Props = ParticleProperties<dim>;

    MaterialPoints();

    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Material points. Relative file names are relative
    /// to @p input_directory (the parameter file's folder).
    void
    parse_parameters(ParameterHandler &prm, const std::string &input_directory);

    /// Seeds the points of every body on @p grid (whose triangulation must
    /// exist), body k with density @p densities[k] and material id k,
    /// replacing any seeded before (the adaptive refinement of the set-up
    /// seeds again on the refined grid). Throws InputError when a body has
    /// no point.
    void
    seed(const BackgroundGrid<dim> &grid, const std::vector<double> &densities);

    /// How many points seed() will put into @p cell, estimated at its
    /// centre: Particles per cell^dim where a regularly seeded body's Region
    /// holds the centre, 0 elsewhere and for the bodies of a Particle file.
    /// Exact where the Regions' edges follow the cells' faces.
    unsigned int
    expected_points(const BackgroundGrid<dim>                              &grid,
                    const typename Triangulation<dim>::cell_iterator &cell) const;

    /// Attaches the (empty) handler to @p grid's triangulation; seed()
    /// starts with it, a resumed run (Checkpoint) loads the points into it.
    void
    initialize(const BackgroundGrid<dim> &grid);

    /**
     * Sorts the points into cells and ranks after they moved, with the
     * cells' boxes and vertex neighbours of @p table (updated here if the
     * grid changed). Points that left through an open face are removed and
     * counted; one that left through any other face is a RunFailure naming
     * its id and position.
     */
    void
    sort_into_cells(const BackgroundGrid<dim> &grid,
                    CellTable<dim>            &table,
                    const double               time);

    using particle_iterator =
      typename Particles::ParticleHandler<dim>::particle_iterator;

    /**
     * The sort of the points in @p leaving, which left their cells of
     * @p table, when the last particle pass of a step has already set the
     * reference locations of all others (locate_in_cell()). Collective.
     */
    void
    relocate(const BackgroundGrid<dim>      &grid,
             const CellTable<dim>           &table,
             const double                    time,
             std::vector<particle_iterator> &leaving);

    /**
     * Stores the points of every cell contiguously again, in the cells'
     * order (collective; relocate() calls it once a quarter of the
     * points moved). The data of a moved point go to whichever slot of
     * deal.II's property pool is free, and the particle loops slow down as
     * a cell's points scatter over memory.
     */
    void
    compact(const CellTable<dim> &table);

    /**
     * Sets the reference location of @p point from its location if it is
     * still inside the Cartesian cell with @p lower corner and @p extent
     * (within 1e-10 of the cell in reference coordinates), and returns
     * false if it is not.
     */
    static bool
    locate_in_cell(Particles::ParticleAccessor<dim> &point,
                   const Point<dim>                 &lower,
                   const std::array<double, dim>    &extent)
    {
      constexpr double  tolerance = 1e-10;
      const Point<dim> &x         = point.get_location();
      Point<dim>        xi;
      bool              inside = true;
      for (unsigned int d = 0; d < dim; ++d)
        {
          xi[d]  = (x[d] - lower[d]) / extent[d];
          inside = inside && xi[d] >= -tolerance && xi[d] <= 1 + tolerance;
        }
      if (inside)
        point.set_reference_location(xi);
      return inside;
    }

    /**
     * The number of new points the ranks before this one create, when each
     * rank creates @p n_local: the offset of this rank's block of new,
     * globally unique ids. Collective.
     */
    static unsigned long long
    points_on_lower_ranks(const unsigned long long n_local,
                          const MPI_Comm           communicator);

    /**
     * The active cell indices of the cells that hold points, in increasing
     * order (the triangulation's order, so that sums over them add up in the
     * same order as a loop over all cells), locally owned. Built
     * from ParticleHandler's list of non-empty cells, so its cost is that of
     * the points' cells, not of the grid: every per-step loop starts from
     * these cells, and empty space costs nothing (doc/performance.md).
     */
    std::vector<unsigned int>
    occupied_cells() const;

    /**
     * Injects the material that entered through the inflow faces in the
     * step of size @p dt that began at @p time (Inflow::advance), as points
     * of @p density at the sites' spacing with the Inflow velocity at
     * time + dt, each on the rank that owns its cell. Collective; the ids
     * follow every id in use in the sites' order, so that they do not
     * depend on the partition. RunFailure when a point's cell is not found.
     */
    void
    inject(BackgroundGrid<dim>       &grid,
           CellTable<dim>            &table,
           const double               time,
           const double               dt,
           const double               density);

    /// Points injected through inflow faces so far (all ranks).
    unsigned long long
    n_injected() const
    {
      return n_injected_total;
    }

    /// Particles removed through open faces so far (all ranks).
    unsigned long long
    n_removed() const
    {
      return n_removed_total;
    }

    /// The counters a resumed run needs and the property layout, by name
    /// (doc/checkpoint.md); the points themselves go with the forest.
    /// load() throws InputError for another layout.
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    /// Keeps the locally owned points (cell, id, location, reference
    /// location, properties) in memory: the state at the start of a step,
    /// which a failed step, having moved them already, writes instead.
    void
    backup(const BackgroundGrid<dim> &grid);
    /// Puts the points of the last backup() back, in their cells and order
    /// (the grid must not have changed since); false without a backup.
    bool
    restore(const BackgroundGrid<dim> &grid);

    /// The properties per point: Props::n_properties, and the deformation
    /// gradient's components when the points carry it.
    unsigned int
    n_properties_per_point() const
    {
      return Props::n_properties +
             (with_deformation_gradient ?
                Props::n_deformation_gradient_components :
                0);
    }

    Particles::ParticleHandler<dim> handler;
    unsigned int                    particles_per_cell = 2;
    /// The points carry F (Props::deformation_gradient), I when seeded or
    /// injected; set before initialize() from the material model.
    bool with_deformation_gradient = false;
    /// Moves into the obstacle's cells that relocate() stopped at its wall
    /// (this rank's, since the run or its resumption began).
    unsigned long long n_stopped_at_obstacle = 0;
    /// Interpolation = GIMP.
    bool                           gimp = false;

    /// How one body is seeded: its Region and Initial velocity, or its
    /// Particle file (Bodies; the one body of `Material points`).
    struct BodySeeding
    {
      BodySeeding()
          : initial_velocity(dim)
      {}
      /// "Material points" or "Bodies/Body k/Material points".
      std::string                    prefix;
      Functions::ParsedFunction<dim> region;
      Functions::ParsedFunction<dim> initial_velocity;
      std::string                    region_expression;
      std::string                    initial_velocity_expression;
      std::string                    particle_file;
    };
    /// Per body (material id), in order.
    std::vector<std::unique_ptr<BodySeeding>> bodies;

  private:
    /// Declares Region, Initial velocity and Particle file in the present
    /// subsection.
    static void
    declare_body_parameters(ParameterHandler &prm);

    /// Seeds body @p body and returns how many points it has on all ranks;
    /// ids follow from @p first_id on.
    unsigned long long
    seed_regular(const BackgroundGrid<dim> &grid,
                 const unsigned int         body,
                 const double               density,
                 const unsigned long long   first_id);
    unsigned long long
    seed_from_file(const BackgroundGrid<dim> &grid,
                   const unsigned int         body,
                   const double               density,
                   const unsigned long long   first_id);
    /// Whether a body after @p body has the point at @p position: where
    /// regions overlap, the highest number has the point (a solid body is
    /// placed into the fluid of body 0).
    bool
    claimed_by_later_body(const unsigned int body,
                          const Point<dim>  &position) const;
    void
    set_initial_properties(ArrayView<double> properties,
                           const Point<dim> &position,
                           const double      mass,
                           const double      density,
                           const unsigned int body) const;

    unsigned long long n_removed_total = 0;
    unsigned long long n_injected_total = 0;
    /// Per inflow face, per site: the box cell (owned or ghost) whose
    /// face holds the site, or -1; rebuilt when the cell table changes.
    std::vector<std::vector<int>> site_cells;
    unsigned int                  site_cells_generation = ~0u;
    /// Points moved to another cell (all ranks) since the memory was last
    /// compacted.
    unsigned long long moved_since_compaction = 0;
    bool               handler_initialized    = false;

    /// The last backup(): per point its cell (active index), id, and
    /// location, reference location and properties in a row.
    bool                               have_backup = false;
    std::vector<unsigned int>          backup_cells;
    std::vector<types::particle_index> backup_ids;
    std::vector<double>                backup_data;
  };
} // namespace impm
