#include <deal.II/base/function.h>
#include <deal.II/base/utilities.h>

#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/numerics/vector_tools.h>

#include <impm/grid/background_grid.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>

#include <cmath>

namespace impm
{
  BoundaryType
  parse_boundary_type(const std::string &name)
  {
    if (name == "no slip")
      return BoundaryType::no_slip;
    if (name == "free slip")
      return BoundaryType::free_slip;
    if (name == "fixed")
      return BoundaryType::fixed;
    if (name == "free")
      return BoundaryType::free;
    if (name == "open")
      return BoundaryType::open;
    throw InputError("unknown boundary type <" + name + ">");
  }

  std::string
  boundary_type_name(const BoundaryType type)
  {
    switch (type)
      {
        case BoundaryType::no_slip:
          return "no slip";
        case BoundaryType::free_slip:
          return "free slip";
        case BoundaryType::fixed:
          return "fixed";
        case BoundaryType::free:
          return "free";
        case BoundaryType::open:
          return "open";
      }
    return "";
  }

  template <int dim>
  BackgroundGrid<dim>::BackgroundGrid(const MPI_Comm communicator)
      : communicator(communicator)
      , fe(FE_Q<dim>(1), dim)
  {
    // Vertex v of FE_Q(1) is deal.II's vertex v (lexicographic); the system
    // element numbers its dofs vertex by vertex.
    for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
      {
        const auto component_and_base = fe.system_to_component_index(i);
        local_dof[component_and_base.second][component_and_base.first] = i;
      }
  }

  template <int dim>
  BackgroundGrid<dim>::~BackgroundGrid()
  {
    dof_handler.clear();
  }

  template <int dim>
  std::string
  BackgroundGrid<dim>::face_name(const unsigned int face)
  {
    static const char *names[] =
      {"Left", "Right", "Bottom", "Top", "Front", "Back"};
    return names[face];
  }

  template <int dim>
  void
  BackgroundGrid<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Grid");
    {
      const std::string zeros =
        dim == 1 ? "0" : (dim == 2 ? "0, 0" : "0, 0, 0");
      const std::string ones = dim == 1 ? "1" : (dim == 2 ? "1, 1" : "1, 1, 1");
      prm.declare_entry("Lower corner",
                        zeros,
                        Patterns::List(Patterns::Double(), dim, dim),
                        "Lower corner of the box (m), " + std::to_string(dim) +
                          " comma-separated coordinates.");
      prm.declare_entry(
        "Upper corner",
        ones,
        Patterns::List(Patterns::Double(), dim, dim),
        "Upper corner of the box (m), " + std::to_string(dim) +
          " comma-separated coordinates; each above the lower corner's.");
      prm.declare_entry(
        "Cell size",
        "0.1",
        Patterns::Double(0),
        "Edge of the coarsest cubic cell (m), > 0. It must divide every edge "
        "of the box into a whole number of cells.");
      prm.enter_subsection("Boundary");
      {
        for (unsigned int face = 0; face < 2 * dim; ++face)
          prm.declare_entry(
            face_name(face),
            "no slip",
            Patterns::Selection("no slip|free slip|fixed|free|open"),
            "Velocity condition on the " + face_name(face) +
              " face: no slip and fixed set the velocity to zero, "
              "free slip its normal component, free and open set "
              "nothing; material points that leave through an open "
              "face are removed and counted, through any other face "
              "the run fails.");
      }
      prm.leave_subsection();
      prm.enter_subsection("Static refinement");
      {
        prm.declare_entry(
          "Levels",
          "0",
          Patterns::Integer(0, 12),
          "Number of refinement levels above the coarse Cell size applied, "
          "before the material points are seeded, to cells whose centre lies "
          "where the Region function is > 0.5.");
        prm.enter_subsection("Region");
        Functions::ParsedFunction<dim>::declare_parameters(prm, 1);
        prm.set("Function expression", "0");
        prm.leave_subsection();
      }
      prm.leave_subsection();
    }
    prm.leave_subsection();
  }

  template <int dim>
  void
  BackgroundGrid<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Grid");
    lower_corner = parse_point<dim>(prm, "Lower corner");
    upper_corner = parse_point<dim>(prm, "Upper corner");
    cell_size    = prm.get_double("Cell size");
    require_positive("Grid/Cell size", cell_size);
    for (unsigned int d = 0; d < dim; ++d)
      {
        if (!(upper_corner[d] > lower_corner[d]))
          throw InputError(
            "Grid/Upper corner = " + prm.get("Upper corner") +
            " is not above Grid/Lower corner = " + prm.get("Lower corner") +
            " in coordinate " + std::to_string(d) +
            ": each upper coordinate must exceed the lower one.");
        const double length = upper_corner[d] - lower_corner[d];
        const double n      = std::round(length / cell_size);
        if (n < 1 || std::abs(n * cell_size - length) > 1e-8 * length)
          throw InputError("Grid/Cell size = " + prm.get("Cell size") +
                           " does not divide the box edge of length " +
                           Utilities::to_string(length) + " in coordinate " +
                           std::to_string(d) +
                           " into a whole number of cells.");
        n_cells_per_direction[d] = static_cast<unsigned int>(n);
      }
    prm.enter_subsection("Boundary");
    for (unsigned int face = 0; face < 2 * dim; ++face)
      boundary_types[face] = parse_boundary_type(prm.get(face_name(face)));
    prm.leave_subsection();
    prm.enter_subsection("Static refinement");
    static_refinement_levels = prm.get_integer("Levels");
    prm.enter_subsection("Region");
    static_refinement_region.parse_parameters(prm);
    prm.leave_subsection();
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  BackgroundGrid<dim>::create_triangulation(const bool refine)
  {
    if constexpr (dim == 1)
      {
        if (Utilities::MPI::n_mpi_processes(communicator) > 1)
          throw InputError(
            "Dimension = 1 runs on one MPI rank only; it was started on " +
            std::to_string(Utilities::MPI::n_mpi_processes(communicator)) +
            " ranks.");
        triangulation = std::make_unique<Triangulation<dim>>(
          Triangulation<dim>::limit_level_difference_at_vertices);
      }
    else
      triangulation =
        std::make_unique<parallel::distributed::Triangulation<dim>>(
          communicator,
          Triangulation<dim>::limit_level_difference_at_vertices);

    std::vector<unsigned int> repetitions(n_cells_per_direction.begin(),
                                          n_cells_per_direction.end());
    GridGenerator::subdivided_hyper_rectangle(*triangulation,
                                              repetitions,
                                              lower_corner,
                                              upper_corner,
                                              /*colorize=*/true);

    for (unsigned int level = 0; refine && level < static_refinement_levels;
         ++level)
      {
        bool any = false;
        for (const auto &cell : triangulation->active_cell_iterators())
          if (cell->is_locally_owned() &&
              static_refinement_region.value(cell->center()) > 0.5)
            {
              cell->set_refine_flag();
              any = true;
            }
        if (Utilities::MPI::logical_or(any, communicator) == false)
          break;
        triangulation->execute_coarsening_and_refinement();
      }
    dof_handler.reinit(*triangulation);
  }

  template <int dim>
  void
  BackgroundGrid<dim>::setup_dofs()
  {
    dof_handler.distribute_dofs(fe);
    locally_owned_dofs = dof_handler.locally_owned_dofs();
    DoFTools::extract_locally_relevant_dofs(dof_handler, locally_relevant_dofs);

    hanging_node_constraints.clear();
    hanging_node_constraints.reinit(locally_relevant_dofs);
    DoFTools::make_hanging_node_constraints(dof_handler,
                                            hanging_node_constraints);
    hanging_node_constraints.close();

    velocity_constraints.clear();
    velocity_constraints.reinit(locally_relevant_dofs);
    DoFTools::make_hanging_node_constraints(dof_handler, velocity_constraints);
    const Functions::ZeroFunction<dim> zero(dim);
    for (unsigned int face = 0; face < 2 * dim; ++face)
      {
        ComponentMask mask(dim, false);
        switch (boundary_types[face])
          {
            case BoundaryType::no_slip:
            case BoundaryType::fixed:
              mask = ComponentMask(dim, true);
              break;
            case BoundaryType::free_slip:
              mask.set(face / 2, true);
              break;
            case BoundaryType::free:
            case BoundaryType::open:
              continue;
          }
        VectorTools::interpolate_boundary_values(mapping,
                                                 dof_handler,
                                                 face,
                                                 zero,
                                                 velocity_constraints,
                                                 mask);
      }
    velocity_constraints.close();

    const Utilities::MPI::Partitioner partitioner(locally_owned_dofs,
                                                  locally_relevant_dofs,
                                                  communicator);
    local_hanging_node_constraints.reinit(hanging_node_constraints,
                                          partitioner);
    local_velocity_constraints.reinit(velocity_constraints, partitioner);
  }

  template <int dim>
  bool
  BackgroundGrid<dim>::box_contains(const Point<dim> &p) const
  {
    for (unsigned int d = 0; d < dim; ++d)
      if (p[d] < lower_corner[d] || p[d] > upper_corner[d])
        return false;
    return true;
  }

  template <int dim>
  typename DoFHandler<dim>::active_cell_iterator
  BackgroundGrid<dim>::dof_cell(
    const typename Triangulation<dim>::active_cell_iterator &cell) const
  {
    return typename DoFHandler<dim>::active_cell_iterator(triangulation.get(),
                                                          cell->level(),
                                                          cell->index(),
                                                          &dof_handler);
  }

  template <int dim>
  unsigned int
  BackgroundGrid<dim>::exit_face(const Point<dim> &p) const
  {
    // The face the point is farthest beyond, relative to the box size.
    unsigned int face  = 0;
    double       worst = -1;
    for (unsigned int d = 0; d < dim; ++d)
      {
        const double below = (lower_corner[d] - p[d]);
        const double above = (p[d] - upper_corner[d]);
        if (below > worst)
          worst = below, face = 2 * d;
        if (above > worst)
          worst = above, face = 2 * d + 1;
      }
    return face;
  }

  template <int dim>
  void
  BackgroundGrid<dim>::save(SavedState &state) const
  {
    std::vector<double> lower, upper, cells;
    for (unsigned int d = 0; d < dim; ++d)
      {
        lower.push_back(lower_corner[d]);
        upper.push_back(upper_corner[d]);
        cells.push_back(n_cells_per_direction[d]);
      }
    state.set("lower_corner", lower);
    state.set("upper_corner", upper);
    state.set("cells_per_axis", cells);
  }

  template <int dim>
  void
  BackgroundGrid<dim>::check_saved(const SavedState &state) const
  {
    SavedState present;
    save(present);
    for (const auto &[name, values] : present.numbers)
      if (!state.has(name) || state.get_vector(name) != values)
        throw InputError("the checkpoint " + state.source() +
                         " was written on another grid: Checkpoint/Resume = "
                         "true needs the Grid/Lower corner, Upper corner and "
                         "Cell size of the checkpoint.");
  }

  template class BackgroundGrid<1>;
  template class BackgroundGrid<2>;
  template class BackgroundGrid<3>;
} // namespace impm
