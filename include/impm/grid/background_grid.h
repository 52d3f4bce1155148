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
#include <impm/grid/nodal_constraints.h>

#include <array>
#include <memory>
#include <string>

namespace impm
{
  using namespace dealii;

  /// The boundary types of doc/grid.md, one per face of the box.
  enum class BoundaryType
  {
    no_slip,
    free_slip,
    fixed,
    free,
    open
  };

  BoundaryType
  parse_boundary_type(const std::string &name);

  std::string
  boundary_type_name(BoundaryType type);

  /**
   * The MPM background grid: a Cartesian box of cubic cells on a p4est
   * triangulation (dim 2, 3) or a serial one (dim 1), with an optional static
   * refinement region, the nodal DoFHandler (FE_Q(1)^dim) and the constraints
   * that hold hanging nodes and the velocity conditions.
   *
   * Boundary ids are deal.II's colorized ones: 0/1 = x-/x+ (Left/Right),
   * 2/3 = y-/y+ (Bottom/Top), 4/5 = z-/z+ (Front/Back).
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

    /// The DoFHandler's iterator of a cell of the triangulation (of a
    /// CellTable entry), for its nodal entries.
    typename DoFHandler<dim>::active_cell_iterator
    dof_cell(
      const typename Triangulation<dim>::active_cell_iterator &cell) const;

    /// The face (boundary id) through which a point outside the box left.
    unsigned int
    exit_face(const Point<dim> &p) const;

    static std::string
    face_name(const unsigned int face);

    MPI_Comm communicator;

  private:
    // Declared before everything that subscribes to it (destroyed last).
    std::unique_ptr<Triangulation<dim>> triangulation;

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
    std::array<BoundaryType, 2 * dim> boundary_types;
    unsigned int                      static_refinement_levels = 0;
    Functions::ParsedFunction<dim>    static_refinement_region;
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
