#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>

#include <deal.II/particles/particle_handler.h>

#include <impm/background_grid.h>
#include <impm/particle_properties.h>

#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  template <int dim>
  class Checkpoint;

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

    /// Seeds the points on @p grid (whose triangulation must exist) with
    /// the given density, replacing any seeded before (the adaptive
    /// refinement of the set-up seeds again on the refined grid). Throws
    /// InputError when no point is seeded.
    void
    seed(const BackgroundGrid<dim> &grid, const double density);

    /// Attaches the (empty) handler to @p grid's triangulation; seed()
    /// starts with it, a resumed run (Checkpoint) loads the points into it.
    void
    initialize(const BackgroundGrid<dim> &grid);

    /**
     * Sorts the points into cells and ranks after they moved. Points that
     * left through an open face are removed and counted; one that left
     * through any other face is a RunFailure naming its id and position.
     */
    void
    sort_into_cells(const BackgroundGrid<dim> &grid, const double time);

    /**
     * The number of new points the ranks before this one create, when each
     * rank creates @p n_local: the offset of this rank's block of new,
     * globally unique ids. Collective.
     */
    static unsigned long long
    points_on_lower_ranks(const unsigned long long n_local,
                          const MPI_Comm           communicator);

    /// Particles removed through open faces so far (all ranks).
    unsigned long long
    n_removed() const
    {
      return n_removed_total;
    }

    Particles::ParticleHandler<dim> handler;
    unsigned int                    particles_per_cell = 2;
    /// Interpolation = GIMP.
    bool                            gimp = false;
    Functions::ParsedFunction<dim>  region;
    Functions::ParsedFunction<dim>  initial_velocity;
    std::string                     particle_file;

  private:
    // Restores the removed-points counter.
    friend class Checkpoint<dim>;

    void
    seed_regular(const BackgroundGrid<dim> &grid, const double density);
    void
    seed_from_file(const BackgroundGrid<dim> &grid, const double density);
    void
    set_initial_properties(ArrayView<double> properties,
                           const Point<dim> &position,
                           const double      mass,
                           const double      density) const;

    struct LostPoint
    {
      types::particle_index id;
      Point<dim>            location;
    };
    std::string            region_expression;
    std::vector<LostPoint> lost_points;
    unsigned long long     n_removed_total = 0;
    bool                   handler_initialized = false;
  };
} // namespace impm
