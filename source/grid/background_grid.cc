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

#include <cmath>
#include <unistd.h>
#include <limits>

namespace impm
{
  namespace
  {
    /**
     * The flat manifold of the box's lattice: a new vertex that lands on a
     * point of the lattice lower + i x step (step = box edge / cells, the
     * Cell size) gets exactly that coordinate, as deal.II's
     * subdivided_hyper_rectangle computes it. The trees' bisection would
     * otherwise put the box's faces and cells an ulp off the box (and a
     * point an ulp inside the box into a solid cell); finer vertices are
     * midpoints, as on any flat manifold.
     */
    template <int dim>
    class BoxLattice : public FlatManifold<dim>
    {
    public:
      BoxLattice(const Point<dim> &lower, const Tensor<1, dim> &step)
        : lower(lower)
        , step(step)
      {}

      std::unique_ptr<Manifold<dim, dim>>
      clone() const override
      {
        return std::make_unique<BoxLattice<dim>>(lower, step);
      }

      Point<dim>
      snap(Point<dim> x) const
      {
        for (unsigned int d = 0; d < dim; ++d)
          {
            const double t = (x[d] - lower[d]) / step[d];
            const double i = std::round(t);
            if (std::abs(t - i) < 1e-9)
              x[d] = lower[d] + i * step[d];
          }
        return x;
      }

      Point<dim>
      project_to_manifold(const ArrayView<const Point<dim>> &,
                          const Point<dim> &candidate) const override
      {
        return snap(candidate);
      }

      void
      get_new_points(const ArrayView<const Point<dim>> &surrounding_points,
                     const Table<2, double>            &weights,
                     ArrayView<Point<dim>> new_points) const override
      {
        FlatManifold<dim>::get_new_points(surrounding_points,
                                          weights,
                                          new_points);
        for (auto &x : new_points)
          x = snap(x);
      }

    private:
      const Point<dim>     lower;
      const Tensor<1, dim> step;
    };
  } // namespace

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
    prm.leave_subsection();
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

    // The trees on the box's lattice (BoxLattice), which refines them.
    Tensor<1, dim> step;
    for (unsigned int d = 0; d < dim; ++d)
      step[d] = (upper_corner[d] - lower_corner[d]) / n_cells_per_direction[d];
    const BoxLattice<dim>     lattice(lower_corner, step);
    std::vector<unsigned int> repetitions(n_trees_per_direction.begin(),
                                          n_trees_per_direction.end());
    {
      Triangulation<dim> trees;
      GridGenerator::subdivided_hyper_rectangle(trees,
                                                repetitions,
                                                lower_corner,
                                                forest_upper_corner,
                                                /*colorize=*/true);
      GridTools::transform([&](const Point<dim> &x) { return lattice.snap(x); },
                           trees);
      trees.set_all_manifold_ids(0);
      triangulation->copy_triangulation(trees);
    }
    triangulation->set_manifold(0, lattice);
    if (!refine) // a resumed run loads its refinement
      {
        dof_handler.reinit(*triangulation);
        return;
      }

    // Down to the Cell size: every cell that touches the closed box, one
    // level per pass (the solid cells along the box's faces come along,
    // the rest of the solid stays coarse); then the static refinement.
    const auto touches_box = [&](const auto &cell) {
      for (unsigned int d = 0; d < dim; ++d)
        if (cell->vertex(0)[d] > upper_corner[d] + 1e-10 * cell_size)
          return false;
      return true;
    };
    const auto in_static_region = [&](const auto &cell) {
      const double inside = static_refinement_region.value(cell->center());
      require_finite_value("Grid/Static refinement/Region",
                           static_refinement_expression,
                           cell->center(),
                           inside);
      return inside > 0.5;
    };
    for (unsigned int pass = 0; pass < base_level + static_refinement_levels;
         ++pass)
      {
        bool any = false;
        collective_check<InputError>(communicator, [&]() {
          for (const auto &cell : triangulation->active_cell_iterators())
            if (cell->is_locally_owned() &&
                (refinement_level(cell) < 0 ?
                   touches_box(cell) :
                   refinement_level(cell) <
                       static_cast<int>(static_refinement_levels) &&
                     !is_solid(cell) && in_static_region(cell)))
              {
                cell->set_refine_flag();
                any = true;
              }
        });
        if (Utilities::MPI::logical_or(any, communicator) == false)
          break;
        triangulation->execute_coarsening_and_refinement();
      }
    if (static_refinement_levels > 0)
      {
        CellTable<dim> table;
        refine_solid_cells(table, [&]() {
          triangulation->execute_coarsening_and_refinement();
        });
      }
    dof_handler.reinit(*triangulation);
  }

  template <int dim>
  void
  BackgroundGrid<dim>::choose_forest()
  {
    // The fewest trees (edge Cell size x 2^L) whose forest covers at most
    // twice the box's volume; among equally few, the least padding. 1D
    // runs on a serial grid, where trees cost nothing: one per cell.
    double box_volume = 1;
    for (unsigned int d = 0; d < dim; ++d)
      box_volume *= n_cells_per_direction[d];
    double best_trees = std::numeric_limits<double>::infinity();
    base_level        = 0;
    for (unsigned int level = 0; dim > 1 && level < 30; ++level)
      {
        const unsigned int edge   = 1u << level;
        double             trees  = 1;
        double             volume = 1;
        bool               wider  = false;
        for (unsigned int d = 0; d < dim; ++d)
          {
            const unsigned int m = (n_cells_per_direction[d] + edge - 1) / edge;
            trees *= m;
            volume *= static_cast<double>(m) * edge;
            wider = wider || n_cells_per_direction[d] > edge;
          }
        if (volume <= 2 * box_volume && trees < best_trees)
          {
            best_trees = trees;
            base_level = level;
          }
        if (!wider) // one tree per direction: coarser trees only pad more
          break;
      }
    const unsigned int edge = 1u << base_level;
    for (unsigned int d = 0; d < dim; ++d)
      {
        n_trees_per_direction[d] =
          (n_cells_per_direction[d] + edge - 1) / edge;
        // The exact upper corner where no padding is needed, so that the
        // box's own faces are the forest's.
        forest_upper_corner[d] =
          n_trees_per_direction[d] * edge == n_cells_per_direction[d] ?
            upper_corner[d] :
            lower_corner[d] +
              n_trees_per_direction[d] * edge * cell_size;
      }
  }

  template <int dim>
  bool
  BackgroundGrid<dim>::flag_solid_cells(const CellTable<dim> &table) const
  {
    bool coarser = false;
    for (const unsigned int s : table.owned_solid_cells)
      {
        const auto &cell   = table.cells[s];
        int         now    = -1; // the finest box cell it touches, now
        int         target = -1; // and after the flags
        for (auto k = table.solid_contacts_begin(s);
             k != table.solid_contacts_end(s);
             ++k)
          {
            const auto &box_cell = table.cells[*k];
            const int   level    = box_cell->level();
            now                  = std::max(now, level);
            target               = std::max(
              target,
              level + (box_cell->is_locally_owned() &&
                               box_cell->refine_flag_set() ?
                                 1 :
                                 0));
          }
        cell->clear_refine_flag();
        cell->clear_coarsen_flag();
        if (cell->level() < target)
          cell->set_refine_flag();
        else if (cell->level() > target && cell->level() > 0)
          cell->set_coarsen_flag();
        coarser = coarser || cell->level() < now;
      }
    return coarser;
  }

  template <int dim>
  void
  BackgroundGrid<dim>::refine_solid_cells(CellTable<dim>              &table,
                                          const std::function<void()> &execute)
  {
    // Each pass refines by one level; the levels bound the passes.
    for (unsigned int pass = 0; pass < 32; ++pass)
      {
        // Called after an execution, which cleared every flag.
        table.update(*this);
        bool any = false;
        for (const unsigned int s : table.owned_solid_cells)
          {
            const auto &cell = table.cells[s];
            for (auto k = table.solid_contacts_begin(s);
                 k != table.solid_contacts_end(s);
                 ++k)
              if (table.cells[*k]->level() > cell->level())
                {
                  cell->set_refine_flag();
                  any = true;
                  break;
                }
          }
        if (!Utilities::MPI::logical_or(any, communicator))
          return;
        execute();
      }
    Assert(false, ExcInternalError());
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
    for (const auto &cell : dof_handler.active_cell_iterators())
      {
        if (cell->is_artificial() || is_solid(cell))
          continue;
        for (const unsigned int face : cell->face_indices())
          {
            if (!cell->at_boundary(face) && !is_solid(cell->neighbor(face)))
              continue;
            std::array<bool, dim> fixed{};
            switch (boundary_types[face])
              {
                case BoundaryType::no_slip:
                case BoundaryType::fixed:
                  fixed.fill(true);
                  break;
                case BoundaryType::free_slip:
                  fixed[face / 2] = true;
                  break;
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

    types::global_cell_index box_cells = 0;
    for (const auto &cell : triangulation->active_cell_iterators())
      if (cell->is_locally_owned() && !is_solid(cell))
        ++box_cells;
    n_box_cells = Utilities::MPI::sum(box_cells, communicator);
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
                         " was written on another grid (or an older forest of trees): "
                         "Checkpoint/Resume = "
                         "true needs the Grid/Lower corner, Upper corner and "
                         "Cell size of the checkpoint.");
  }

  template class BackgroundGrid<1>;
  template class BackgroundGrid<2>;
  template class BackgroundGrid<3>;
} // namespace impm
