// BackgroundGrid: the forest of few trees on the box's lattice, its
// padding of solid cells and their refinement
// (doc/adaptivity_and_parallel.md, "A forest of few trees").
#include <deal.II/distributed/tria.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/manifold.h>

#include <impm/core/collective_check.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>

#include <cmath>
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
      GridTools::transform(
        [&](const Point<dim> &x) {
          return lattice.snap(x);
        },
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
    // the rest of the solid stays coarse); then the static refinement and
    // the obstacle's fine staircase.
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
    const unsigned int fine_levels =
      std::max(static_refinement_levels, obstacle.levels);
    for (unsigned int pass = 0; pass < base_level + fine_levels; ++pass)
      {
        bool any = false;
        collective_check<InputError>(communicator, [&]() {
          for (const auto &cell : triangulation->active_cell_iterators())
            if (cell->is_locally_owned() &&
                (refinement_level(cell) < 0
                   ? touches_box(cell)
                   : refinement_level(cell) < obstacle_level(cell) ||
                       (refinement_level(cell) <
                          static_cast<int>(static_refinement_levels) &&
                        !is_solid(cell) && in_static_region(cell))))
              {
                cell->set_refine_flag();
                any = true;
              }
        });
        if (Utilities::MPI::logical_or(any, communicator) == false)
          break;
        triangulation->execute_coarsening_and_refinement();
      }
    if (fine_levels > 0)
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
        n_trees_per_direction[d] = (n_cells_per_direction[d] + edge - 1) / edge;
        // The exact upper corner where no padding is needed, so that the
        // box's own faces are the forest's.
        forest_upper_corner[d] =
          n_trees_per_direction[d] * edge == n_cells_per_direction[d]
            ? upper_corner[d]
            : lower_corner[d] + n_trees_per_direction[d] * edge * cell_size;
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
            target               = std::max(target,
                              level + (box_cell->is_locally_owned() &&
                                           box_cell->refine_flag_set()
                                                       ? 1
                                                       : 0));
          }
        cell->clear_refine_flag();
        cell->clear_coarsen_flag();
        if (cell->level() < target)
          cell->set_refine_flag();
        else if (cell->level() > target && cell->level() > 0 &&
                 (refinement_level(cell) > 0 || !is_obstacle(cell)))
          cell->set_coarsen_flag(); // the obstacle's: not beyond Cell size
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

  // The class is instantiated in background_grid.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                                 \
  template void BackgroundGrid<dim>::create_triangulation(const bool);        \
  template void BackgroundGrid<dim>::choose_forest();                         \
  template bool BackgroundGrid<dim>::flag_solid_cells(const CellTable<dim> &) \
    const;                                                                    \
  template void BackgroundGrid<dim>::refine_solid_cells(                      \
    CellTable<dim> &,                                                         \
    const std::function<void()> &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
