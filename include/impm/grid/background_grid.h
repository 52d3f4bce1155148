#pragma once

#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/point.h>

#include <deal.II/lac/affine_constraints.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_cartesian.h>
#include <deal.II/grid/tria.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/boundary_type.h>
#include <impm/grid/nodal_constraints.h>
#include <impm/grid/inflow.h>
#include <impm/grid/obstacle.h>

#include <array>
#include <functional>
#include <limits>
#include <memory>
#include <string>

namespace impm
{
  using namespace dealii;

  template <int dim>
  class CellTable;


  /**
   * The MPM background grid: a Cartesian box of cubic cells on a p4est
   * triangulation (dim 2, 3) or a serial one (dim 1), with an optional static
   * refinement region, the nodal DoFHandler (FE_Q(1)^dim) and the constraints
   * that hold hanging nodes and the velocity conditions.
   *
   * The forest (doc/adaptivity_and_parallel.md, "A forest of few trees"):
   * in 2D and 3D the coarse cells (p4est's trees) have edge Cell size x
   * 2^base_level, as few as the box allows with the forest covering at most
   * twice its volume. Where the box's cell counts are no multiple of
   * 2^base_level the forest reaches beyond the box's upper faces; the cells
   * there are *solid* (is_solid()): they hold no points and no pressure
   * unknowns, the cell tables see their faces to the box as the box's walls,
   * and each is kept at least as fine as the box cells it touches, so that
   * no box node hangs on a solid cell. A cell's refinement level counts
   * from the Cell size (refinement_level()).
   *
   * Face numbers are deal.II's: 0/1 = x-/x+ (Left/Right), 2/3 = y-/y+
   * (Bottom/Top), 4/5 = z-/z+ (Front/Back); a box cell's face f on the box's
   * surface lies on box face f.
   */
  template <int dim>
  class BackgroundGrid
  {
  public:
    static constexpr unsigned int vertices_per_cell = 1u << dim;

    explicit BackgroundGrid(const MPI_Comm communicator);
    ~BackgroundGrid();

    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Grid; throws InputError for inconsistent values.
    void
    parse_parameters(ParameterHandler &prm);

    /// Builds the coarse box and (with @p refine) the static refinement; a
    /// resumed run loads its refinement onto the coarse box instead.
    void
    create_triangulation(const bool refine = true);

    /// Distributes the nodal dofs and builds both constraint objects.
    void
    setup_dofs();

    Triangulation<dim> &
    get_triangulation()
    {
      return *triangulation;
    }
    const Triangulation<dim> &
    get_triangulation() const
    {
      return *triangulation;
    }

    /// True where the point lies in the closed box.
    bool
    box_contains(const Point<dim> &p) const;

    /**
     * The solid-cell predicate: true for a cell (active or not) of the
     * forest that lies outside the box (its centre does; cells never
     * straddle the box's faces once the grid is built), or at Cell size or
     * finer that is solid as a whole in the obstacle's staircase
     * (doc/geometry.md). Solid cells hold no material; their faces to box
     * cells are walls: of the box, or of the obstacle (is_obstacle()).
     */
    bool
    is_solid(const typename Triangulation<dim>::cell_iterator &cell) const
    {
      const Point<dim> centre = cell->center();
      for (unsigned int d = 0; d < dim; ++d)
        if (centre[d] < lower_corner[d] || centre[d] > upper_corner[d])
          return true;
      const int level = refinement_level(cell);
      return level >= 0 && obstacle.solid_cell(centre, level);
    }

    /// True for a solid cell inside the box: a cell of the obstacle.
    bool
    is_obstacle(const typename Triangulation<dim>::cell_iterator &cell) const
    {
      const int level = refinement_level(cell);
      if (!obstacle.exists() || level < 0)
        return false;
      const Point<dim> centre = cell->center();
      for (unsigned int d = 0; d < dim; ++d)
        if (centre[d] < lower_corner[d] || centre[d] > upper_corner[d])
          return false;
      return obstacle.solid_cell(centre, level);
    }

    /// True for a cell (active or not) that lies whole inside the box and
    /// neither holds nor touches the obstacle: box cells may be coarsened
    /// into it (AdaptiveRefinement, Minimum level below 0). The obstacle's
    /// cells and their neighbours stay at Cell size or finer, so that its
    /// staircase is the Cell size's (or finer).
    bool
    may_coarsen_into(
      const typename Triangulation<dim>::cell_iterator &cell) const
    {
      const double tolerance = 1e-6 * cell_size;
      for (unsigned int d = 0; d < dim; ++d)
        if (cell->vertex(0)[d] < lower_corner[d] - tolerance ||
            cell->vertex((1u << dim) - 1)[d] > upper_corner[d] + tolerance)
          return false;
      return !obstacle.near(cell->vertex(0), cell->vertex((1u << dim) - 1));
    }

    /// The level a box cell (active or not) must have at least because it
    /// lies within one fine cell of the obstacle's fine staircase
    /// (Criterion = obstacle): the staircase's, so that no grid cell
    /// straddles it and the two layers of cells in front of it are as fine
    /// as its steps (the obstacle's face pressure extrapolates from them);
    /// the lowest int elsewhere (no bound).
    int
    obstacle_level(const typename Triangulation<dim>::cell_iterator &cell) const
    {
      if (obstacle.levels == 0 || refinement_level(cell) < 0 ||
          is_solid(cell) ||
          !obstacle.within(cell->vertex(0),
                           cell->vertex((1u << dim) - 1),
                           cell_size / (1u << obstacle.levels)))
        return std::numeric_limits<int>::min();
      return static_cast<int>(obstacle.levels);
    }

    /// Evaluates the obstacle on its lattice (after parse_parameters), with
    /// a fine staircase @p levels below Cell size near it (Adaptive
    /// refinement/Criterion = obstacle; 0: the Cell size's).
    void
    build_obstacle(const unsigned int levels);

    /// Refinement level above the Cell size (negative for coarse solid
    /// cells).
    int
    refinement_level(
      const typename Triangulation<dim>::cell_iterator &cell) const
    {
      return cell->level() - static_cast<int>(base_level);
    }

    /**
     * Sets the flags of the locally owned solid cells of @p table so that
     * each stays as fine as the box cells it touches will be (their
     * present level and refine flag): a refine flag where it would be
     * coarser, a coarsen flag where it would be finer. Returns whether a
     * solid cell is coarser than a box cell it touches now (then the grid
     * is refined again, refine_solid_cells()).
     */
    bool
    flag_solid_cells(const CellTable<dim> &table) const;

    /**
     * After a change of the grid: refines the solid cells coarser than a
     * box cell they touch, until none is (collective; with the caller's
     * @p execute, which moves what lives on the cells along, and @p table
     * rebuilt in between).
     */
    void
    refine_solid_cells(CellTable<dim>              &table,
                       const std::function<void()> &execute);

    /// The DoFHandler's iterator of a cell of the triangulation (of a
    /// CellTable entry), for its nodal entries.
    typename DoFHandler<dim>::active_cell_iterator
    dof_cell(
      const typename Triangulation<dim>::active_cell_iterator &cell) const;

    /// Sets the inflow faces' nodal velocities, the conditions that
    /// local_velocity_constraints.distribute() applies, to the Inflow
    /// velocity at @p time (each step: the step's start, as the body force).
    void
    set_inflow_time(const double time);

    /// The velocity condition of an inflow face's node (a locally relevant
    /// dof of inflow_dofs), as set by set_inflow_time().
    double
    inflow_velocity(const types::global_dof_index dof) const;

    /// False where a point at @p x that crossed the wall face @p face may
    /// leave: an inflow face whose Inflow velocity at the face point
    /// nearest @p x points out of the box at the step's start is an outlet
    /// there (doc/geometry.md, "Inflow"). The position updates put a point
    /// that crossed a wall back on it where this is true.
    bool
    holds_at_wall(const unsigned int face, const Point<dim> &x) const;

    /// The face (boundary id) through which a point outside the box left.
    unsigned int
    exit_face(const Point<dim> &p) const;

    static std::string
    face_name(const unsigned int face);

    MPI_Comm communicator;

  private:
    // Declared before everything that subscribes to it (destroyed last).
    std::unique_ptr<Triangulation<dim>> triangulation;

    /// Sets base_level, the trees and the forest's upper corner.
    void
    choose_forest();

    /// Throws InputError when the box's cells would not fit into the
    /// ranks' memory (before anything is allocated).
    void
    require_memory_for_cells() const;

    /// A cell count per direction that p4est's and deal.II's indices hold.
    static constexpr double max_cells_per_direction = 1 << 30;

  public:
    /// The box and its coarse cells, by name (doc/checkpoint.md);
    /// check_saved() throws InputError when @p state was written on another
    /// grid.
    void
    save(SavedState &state) const;
    void
    check_saved(const SavedState &state) const;

    Point<dim>                        lower_corner;
    Point<dim>                        upper_corner;
    double                            cell_size = 0;
    std::array<unsigned int, dim>     n_cells_per_direction;
    /// The forest: trees of edge cell_size x 2^base_level, as many per
    /// direction, covering the box up to forest_upper_corner.
    unsigned int                      base_level = 0;
    std::array<unsigned int, dim>     n_trees_per_direction;
    Point<dim>                        forest_upper_corner;
    /// Active cells of the box (not solid) on all ranks; set by
    /// setup_dofs().
    types::global_cell_index          n_box_cells = 0;
    /// The box's faces (deal.II's face numbers), then the obstacle's.
    std::array<BoundaryType, 2 * dim + 1> boundary_types;
    Obstacle<dim>                         obstacle;
    /// The faces of type inflow: their velocity and injection sites.
    Inflow<dim>                           inflow;
    /// The locally relevant dofs of inflow faces that no other condition
    /// (a wall's, a hanging node's) holds, sorted by dof.
    struct InflowDof
    {
      types::global_dof_index dof;
      unsigned int            local; // in the nodal vectors' local storage
      unsigned int            component;
      Point<dim>              vertex;
      double                  value = 0;
    };
    std::vector<InflowDof>                inflow_dofs;
    double                                inflow_time = 0;
    unsigned int                      static_refinement_levels = 0;
    Functions::ParsedFunction<dim>    static_refinement_region;
    std::string                       static_refinement_expression;
    MappingCartesian<dim>             mapping;
    FESystem<dim>                     fe;
    DoFHandler<dim>                   dof_handler;
    IndexSet                          locally_owned_dofs;
    IndexSet                          locally_relevant_dofs;
    /// Hanging nodes only: condenses P2G contributions onto master nodes.
    AffineConstraints<double> hanging_node_constraints;
    /// Hanging nodes and the velocity conditions of the walls.
    AffineConstraints<double> velocity_constraints;
    /// The two in the nodal vectors' local storage: the per-step
    /// distribute() calls go through these (NodalConstraints).
    NodalConstraints local_hanging_node_constraints;
    NodalConstraints local_velocity_constraints;
    /// local_dof[v][c]: cell-local dof of vertex v, component c.
    std::array<std::array<unsigned int, dim>, vertices_per_cell> local_dof;
  };
} // namespace impm
