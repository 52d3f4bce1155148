#include <deal.II/base/utilities.h>

#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/manifold.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/core/collective_check.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>

#include <algorithm>
#include <cmath>
#include <unistd.h>
#include <limits>

namespace impm
{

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
    // The faces of the box, then the obstacle's (face 2 dim).
    static const char *names[] =
      {"Left", "Right", "Bottom", "Top", "Front", "Back"};
    return face == 2 * dim ? std::string("Obstacle") : names[face];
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
            Patterns::Selection("no slip|free slip|fixed|free|open|inflow"),
            "Velocity condition on the " + face_name(face) +
              " face: no slip and fixed set the velocity to zero, "
              "free slip its normal component, free and open set "
              "nothing, inflow sets it to the Inflow velocity and "
              "injects the material that enters (doc/geometry.md); "
              "material points that leave through an open "
              "face are removed and counted, through any other face "
              "the run fails.");
        Inflow<dim>::declare_parameters(prm);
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
    Obstacle<dim>::declare_parameters(prm);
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
        if (!std::isfinite(length) || !(n <= max_cells_per_direction))
          throw InputError(
            "Grid/Cell size = " + prm.get("Cell size") +
            " divides the box edge of length " + number_text(length) +
            " in coordinate " + std::to_string(d) + " into " +
            number_text(n) + " cells; at most " +
            number_text(max_cells_per_direction) +
            " per coordinate are allowed.");
        if (n < 1 || std::abs(n * cell_size - length) > 1e-8 * length)
          throw InputError("Grid/Cell size = " + prm.get("Cell size") +
                           " does not divide the box edge of length " +
                           Utilities::to_string(length) + " in coordinate " +
                           std::to_string(d) +
                           " into a whole number of cells.");
        n_cells_per_direction[d] = static_cast<unsigned int>(n);
      }
    choose_forest();
    prm.enter_subsection("Boundary");
    for (unsigned int face = 0; face < 2 * dim; ++face)
      boundary_types[face] = parse_boundary_type(prm.get(face_name(face)));
    inflow.parse_parameters(prm);
    prm.leave_subsection();
    obstacle.parse_parameters(prm);
    boundary_types[2 * dim] = obstacle.boundary_type;
    prm.enter_subsection("Static refinement");
    static_refinement_levels = prm.get_integer("Levels");
    prm.enter_subsection("Region");
    static_refinement_expression = parse_function(static_refinement_region,
                                                  prm,
                                                  "Grid/Static refinement/Region");
    prm.leave_subsection();
    prm.leave_subsection();
    prm.leave_subsection();
    require_memory_for_cells();
  }

  template <int dim>
  void
  BackgroundGrid<dim>::build_obstacle(const unsigned int levels)
  {
    // After parse_parameters' memory check: a lattice too large for memory
    // is refused before its function is evaluated cell by cell.
    obstacle.build(lower_corner, cell_size, n_cells_per_direction, levels);
  }

  template <int dim>
  void
  BackgroundGrid<dim>::require_memory_for_cells() const
  {
    // Measured peak memory of an almost empty box (doc/grid.md): about
    // 600 bytes per cell in 2D and 1.5 kB in 3D, 1D taken as 2D.
    const double bytes_per_cell = (dim == 3 ? 1500. : 600.);
    double       n_cells        = 1;
    for (unsigned int d = 0; d < dim; ++d)
      n_cells *= n_cells_per_direction[d];
    // The static refinement multiplies the cells of its region by
    // 2^(dim levels); the region's share of the box from a lattice of
    // about 4096 samples.
    if (static_refinement_levels > 0)
      {
        const unsigned int m = dim == 1 ? 4096 : (dim == 2 ? 64 : 16);
        unsigned int       inside = 0;
        for (unsigned int k = 0; k < Utilities::pow(m, dim); ++k)
          {
            Point<dim>   x;
            unsigned int rest = k;
            for (unsigned int d = 0; d < dim; ++d, rest /= m)
              x[d] = lower_corner[d] + (rest % m + 0.5) / m *
                                         (upper_corner[d] - lower_corner[d]);
            inside += static_refinement_region.value(x) > 0.5;
          }
        const double share = double(inside) / Utilities::pow(m, dim);
        n_cells *= 1 - share + share * std::pow(2., dim * double(
                                                       static_refinement_levels));
      }
    const double needed = n_cells * bytes_per_cell;

    // The memory of the nodes the ranks run on: this node's times the
    // number of nodes, counted as ranks over ranks on this node.
    MPI_Comm node;
    MPI_Comm_split_type(
      communicator, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    const double ranks_here = Utilities::MPI::n_mpi_processes(node);
    MPI_Comm_free(&node);
    const double node_memory = double(sysconf(_SC_PHYS_PAGES)) *
                               double(sysconf(_SC_PAGE_SIZE));
    const double available =
      Utilities::MPI::min(node_memory / ranks_here, communicator) *
      Utilities::MPI::n_mpi_processes(communicator);
    if (needed > available)
      {
        std::string counts;
        for (unsigned int d = 0; d < dim; ++d)
          counts += (d ? " x " : "") + std::to_string(n_cells_per_direction[d]);
        throw InputError(
          "Grid/Cell size = " + number_text(cell_size) + " makes a grid of " +
          counts +
          (static_refinement_levels > 0 ?
             " cells and Grid/Static refinement/Levels = " +
               std::to_string(static_refinement_levels) + " about " :
             std::string(" = ")) +
          number_text(n_cells) + " cells, which would need about " +
          number_text(needed / 1e9) +
          " GB; the " +
          std::to_string(Utilities::MPI::n_mpi_processes(communicator)) +
          " rank(s) have about " + number_text(available / 1e9) +
          " GB of memory. Use a larger Cell size, a smaller box (Grid/Lower "
          "corner, Grid/Upper corner)" +
          (static_refinement_levels > 0 ? std::string(" or fewer levels") :
                                          std::string()) +
          ".");
      }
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
    // The walls' conditions on the box cells' faces on the box's surface
    // (at the forest's boundary or towards a solid cell), as
    // VectorTools::interpolate_boundary_values sets them: dofs already
    // constrained (hanging) keep their constraint.
    std::vector<types::global_dof_index> face_dofs(fe.n_dofs_per_face());
    // The inflow faces' dofs with their vertex, taken after the walls: a
    // node shared with a wall keeps the wall's condition.
    std::vector<InflowDof> inflow_nodes;
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (cell->is_artificial() || is_solid(cell))
          continue;
        for (const unsigned int face : cell->face_indices())
          {
            if (!cell->at_boundary(face) && !is_solid(cell->neighbor(face)))
              continue;
            // Free slip on the obstacle: the normal of the staircase's face.
            const bool obstacle_face =
              !cell->at_boundary(face) && is_obstacle(cell->neighbor(face));
            std::array<bool, dim> fixed{};
            switch (boundary_types[obstacle_face ? 2 * dim : face])
              {
                case BoundaryType::no_slip:
                case BoundaryType::fixed:
                  fixed.fill(true);
                  break;
                case BoundaryType::free_slip:
                  fixed[face / 2] = true;
                  break;
                case BoundaryType::inflow:
                  cell->face(face)->get_dof_indices(face_dofs);
                  for (unsigned int i = 0; i < face_dofs.size(); ++i)
                    inflow_nodes.push_back(
                      {face_dofs[i],
                       0,
                       fe.face_system_to_component_index(i).first,
                       cell->face(face)->vertex(
                         fe.face_system_to_component_index(i).second)});
                  continue;
                case BoundaryType::free:
                case BoundaryType::open:
                  continue;
              }
            cell->face(face)->get_dof_indices(face_dofs);
            for (unsigned int i = 0; i < face_dofs.size(); ++i)
              if (fixed[fe.face_system_to_component_index(i).first] &&
                  velocity_constraints.can_store_line(face_dofs[i]) &&
                  !velocity_constraints.is_constrained(face_dofs[i]))
                velocity_constraints.add_line(face_dofs[i]);
          }
      }
    velocity_constraints.close();

    const Utilities::MPI::Partitioner partitioner(locally_owned_dofs,
                                                  locally_relevant_dofs,
                                                  communicator);
    local_hanging_node_constraints.reinit(hanging_node_constraints,
                                          partitioner);
    local_velocity_constraints.reinit(velocity_constraints, partitioner);

    // The inflow's nodes are not lines of velocity_constraints: their values
    // change with time, and a hanging node on the face interpolates them
    // (NodalConstraints::set_prescribed_values).
    inflow_dofs.clear();
    for (InflowDof node : inflow_nodes)
      if (!velocity_constraints.is_constrained(node.dof))
        {
          node.local = partitioner.global_to_local(node.dof);
          inflow_dofs.push_back(node);
        }
    std::sort(inflow_dofs.begin(),
              inflow_dofs.end(),
              [](const auto &a, const auto &b) { return a.dof < b.dof; });
    inflow_dofs.erase(std::unique(inflow_dofs.begin(),
                                  inflow_dofs.end(),
                                  [](const auto &a, const auto &b) {
                                    return a.dof == b.dof;
                                  }),
                      inflow_dofs.end());
    set_inflow_time(inflow_time);

    types::global_cell_index box_cells = 0;
    for (const auto &cell : triangulation->active_cell_iterators())
      if (cell->is_locally_owned() && !is_solid(cell))
        ++box_cells;
    n_box_cells = Utilities::MPI::sum(box_cells, communicator);
  }

  template <int dim>
  bool
  BackgroundGrid<dim>::holds_at_wall(const unsigned int face,
                                     const Point<dim>  &x) const
  {
    if (boundary_types[face] != BoundaryType::inflow)
      return true;
    const unsigned int normal = face / 2;
    Point<dim>         on_face = x;
    on_face[normal] = face % 2 ? upper_corner[normal] : lower_corner[normal];
    const double outward = (face % 2 ? 1. : -1.) *
                           inflow.velocity(on_face, inflow_time)[normal];
    return !(outward > 0);
  }

  template <int dim>
  void
  BackgroundGrid<dim>::set_inflow_time(const double time)
  {
    inflow_time = time;
    std::vector<std::pair<unsigned int, double>> owned;
    for (InflowDof &node : inflow_dofs)
      {
        node.value = inflow.velocity(node.vertex, time)[node.component];
        if (locally_owned_dofs.is_element(node.dof))
          owned.emplace_back(node.local, node.value);
      }
    local_velocity_constraints.set_prescribed_values(std::move(owned));
  }

  template <int dim>
  double
  BackgroundGrid<dim>::inflow_velocity(
    const types::global_dof_index dof) const
  {
    const auto value_of = [this](const types::global_dof_index i,
                                 double                       &value) {
      const auto node = std::lower_bound(
        inflow_dofs.begin(),
        inflow_dofs.end(),
        i,
        [](const InflowDof &a, const types::global_dof_index b) {
          return a.dof < b;
        });
      if (node == inflow_dofs.end() || node->dof != i)
        return false;
      value = node->value;
      return true;
    };
    double value = 0;
    if (value_of(dof, value))
      return value;
    // A node of the face that a wall or a hanging-node line holds: the
    // line's value from its masters (inflow nodes, or wall nodes at 0).
    Assert(velocity_constraints.is_constrained(dof),
           ExcMessage("not a dof of an inflow face"));
    value = velocity_constraints.get_inhomogeneity(dof);
    for (const auto &[master, weight] :
         *velocity_constraints.get_constraint_entries(dof))
      if (double m = 0; value_of(master, m))
        value += weight * m;
    return value;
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
    // The forest the saved refinement lives on.
    state.set("forest_trees_per_axis",
              std::vector<double>(n_trees_per_direction.begin(),
                                  n_trees_per_direction.end()));
    // The obstacle's cells: a checkpoint's points lie outside them.
    state.set("obstacle_cells",
              std::vector<double>{static_cast<double>(obstacle.n_solid_cells),
                                  obstacle.checksum});
  }

  template <int dim>
  void
  BackgroundGrid<dim>::check_saved(const SavedState &state) const
  {
    SavedState present;
    save(present);
    for (const auto &[name, values] : present.numbers)
      if (name == "obstacle_cells")
        {
          // A checkpoint from before obstacles had none.
          if (state.has(name) ? state.get_vector(name) != values :
                                obstacle.exists())
            throw InputError(
              "the checkpoint " + state.source() +
              " was written with another Grid/Obstacle: Checkpoint/Resume = "
              "true needs the obstacle of the checkpoint (its points lie "
              "outside that obstacle's cells only).");
        }
      else if (!state.has(name) || state.get_vector(name) != values)
        throw InputError("the checkpoint " + state.source() +
                         " was written on another grid (or an older forest of trees): "
                         "Checkpoint/Resume = "
                         "true needs the Grid/Lower corner, Upper corner and "
                         "Cell size of the checkpoint.");
  }

  template class BackgroundGrid<1>;
  template class BackgroundGrid<2>;
  template class BackgroundGrid<3>;
} // namespace impm
