#include <deal.II/base/mpi.h>

#include <deal.II/distributed/tria.h>
#include <deal.II/distributed/tria_base.h>

#include <impm/core/exceptions.h>
#include <impm/grid/adaptive_refinement.h>
#include <impm/grid/cell_field_transfer.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>

namespace impm
{
  template <int dim>
  AdaptiveRefinement<dim>::~AdaptiveRefinement()
  {
    weight_connection.disconnect();
  }

  template <int dim>
  void
  AdaptiveRefinement<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Grid");
    prm.enter_subsection("Adaptive refinement");
    prm.declare_entry(
      "Enabled",
      "false",
      Patterns::Bool(),
      "Refine the grid near the free surface or the material and coarsen it "
      "elsewhere, every Interval steps (Dimension 2 or 3, Interpolation = "
      "MPM, not with the advected level set or the moving-mesh scheme).");
    prm.declare_entry("Maximum level",
                      "2",
                      Patterns::Integer(1, 12),
                      "Refinement levels above the coarse Cell size: the "
                      "finest cells have edge Cell size / 2^Maximum level.");
    prm.declare_entry(
      "Minimum level",
      "0",
      Patterns::Integer(-30, 11),
      "The level the cells away from the surface (or material) coarsen to: "
      "0 keeps them at Cell size; a negative level lets them coarsen beyond "
      "it, to cells of edge Cell size x 2^-Minimum level, at most to the "
      "forest's trees (a lower value means the trees), wherever such a cell "
      "lies whole inside the box: the air and the deep water with Criterion "
      "= free surface, the cells without points with Criterion = material "
      "(a solid's cells stay at Cell size at least). Inside Grid/Static "
      "refinement/Region the static Levels hold instead.");
    prm.declare_entry(
      "Criterion",
      "free surface",
      Patterns::MultipleSelection("free surface|material|obstacle"),
      "free surface: refine the cells near a fluid-air crossing of the level "
      "set (iMPM, WCMPM). material: refine the cells near any cell holding "
      "material points. One of the two, optionally with obstacle (as in "
      "'free surface, obstacle'): the Grid/Obstacle's staircase is that of "
      "the finest cells near it, and the cells within one finest cell of "
      "it stay at Maximum level (doc/geometry.md).");
    prm.declare_entry(
      "Band width",
      "3",
      Patterns::Double(0),
      "A cell is refined when its centre lies within this many cells of its "
      "own size of the surface (or material), and coarsened beyond this "
      "many plus one cells of its parent's size. Points move up to CFL "
      "number cells per step, so Band width should be at least CFL number x "
      "Interval.");
    prm.declare_entry(
      "Interval",
      "5",
      Patterns::Integer(1),
      "Steps between two adaptations. On more than one MPI rank, also the "
      "steps between two checks of the load balance (with or without "
      "Enabled): the cells are repartitioned, each weighing 1 + 10 x the "
      "points it holds, when a rank's summed weight is more than 10% above "
      "the mean.");
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  AdaptiveRefinement<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Grid");
    prm.enter_subsection("Adaptive refinement");
    enabled       = prm.get_bool("Enabled");
    maximum_level = prm.get_integer("Maximum level");
    minimum_level = prm.get_integer("Minimum level");
    if (minimum_level >= static_cast<int>(maximum_level))
      throw InputError(
        "Grid/Adaptive refinement/Minimum level = " +
        std::to_string(minimum_level) +
        " is not below Maximum level = " + std::to_string(maximum_level) +
        ": the cells away from the surface must be coarser than those at "
        "it.");
    const std::vector<std::string> criteria =
      Utilities::split_string_list(prm.get("Criterion"));
    const auto names = [&](const std::string &name) {
      return std::count(criteria.begin(), criteria.end(), name);
    };
    if (names("free surface") + names("material") != 1)
      throw InputError(
        "Grid/Adaptive refinement/Criterion = " + prm.get("Criterion") +
        " must name exactly one of free surface and material (optionally "
        "with obstacle, as in 'free surface, obstacle').");
    criterion = names("material") > 0 ? Criterion::material
                                      : Criterion::free_surface;
    refines_obstacle = names("obstacle") > 0;
    band_width    = prm.get_double("Band width");
    interval      = prm.get_integer("Interval");
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  AdaptiveRefinement<dim>::initialize(BackgroundGrid<dim> &grid,
                                      MaterialPoints<dim> &points)
  {
    if constexpr (dim > 1)
      {
        using cell_iterator = typename Triangulation<dim>::cell_iterator;
        using CellStatus    = typename Triangulation<dim>::CellStatus;
        weight_connection.disconnect();
        weight_connection = grid.get_triangulation().signals.weight.connect(
          [&points](const cell_iterator &cell,
                    const CellStatus     status) -> unsigned int {
            unsigned int n = 0;
            if (status == Triangulation<dim>::CELL_COARSEN)
              for (const auto &child : cell->child_iterators())
                n += points.handler.n_particles_in_cell(child);
            else if (status != Triangulation<dim>::CELL_INVALID)
              n = points.handler.n_particles_in_cell(cell);
            return cell_weight(n);
          });
      }
    (void)grid;
    (void)points;
  }

  template <int dim>
  void
  AdaptiveRefinement<dim>::partition_for_seeding(
    BackgroundGrid<dim>       &grid,
    const MaterialPoints<dim> &points) const
  {
    if constexpr (dim > 1)
      {
        if (Utilities::MPI::n_mpi_processes(grid.communicator) == 1)
          return;
        using cell_iterator = typename Triangulation<dim>::cell_iterator;
        using CellStatus    = typename Triangulation<dim>::CellStatus;
        auto &triangulation =
          dynamic_cast<parallel::distributed::Triangulation<dim> &>(
            grid.get_triangulation());
        const boost::signals2::scoped_connection weights =
          triangulation.signals.weight.connect(
            [&](const cell_iterator &cell, const CellStatus) -> unsigned int {
              return cell_weight(points.expected_points(grid, cell));
            });
        triangulation.repartition();
      }
    (void)grid;
    (void)points;
  }

  template <int dim>
  bool
  AdaptiveRefinement<dim>::flag_cells(const BackgroundGrid<dim> &grid,
                                      const CellTable<dim>      &table,
                                      const LevelSet<dim>       &level_set,
                                      MaterialPoints<dim>       &points,
                                      const bool                 initial)
  {
    const unsigned int n        = table.n_cells();
    const int          coarsest = coarsest_level(grid);
    const double       infinity = std::numeric_limits<double>::max();

    // The seed cells, on the owned cells, then on the ghosts.
    distance.assign(n, infinity);
    for (const unsigned int c : table.owned_cells)
      {
        bool seed = false;
        if (criterion == Criterion::material)
          seed = points.handler.n_particles_in_cell(table.cells[c]) > 0;
        else
          for (auto k = table.vertex_neighbors_begin(c);
               k != table.vertex_neighbors_end(c) && !seed;
               ++k)
            seed = level_set.type[*k] != level_set.type[c];
        if (seed)
          distance[c] = 0;
      }
    table.exchange_to_ghosts(distance);

    // Shortest centre-to-centre paths, cut beyond the largest distance any
    // flag reads (a coarse cell's coarsening threshold).
    const double cut =
      (band_width + 2) * 2 * grid.cell_size * std::ldexp(1., -coarsest);
    const auto   relax = [&](const unsigned int c) {
      double best = distance[c];
      for (auto k = table.vertex_neighbors_begin(c);
           k != table.vertex_neighbors_end(c);
           ++k)
        if (distance[*k] < infinity)
          best = std::min(best,
                          distance[*k] +
                            table.centres[c].distance(table.centres[*k]));
      if (best < distance[c] && best <= cut)
        {
          distance[c] = best;
          return true;
        }
      return false;
    };
    std::vector<unsigned char> queued(n, 0);
    std::deque<unsigned int>   queue;
    for (const unsigned int c : table.owned_cells)
      queue.push_back(c), queued[c] = 1;
    while (true)
      {
        while (!queue.empty())
          {
            const unsigned int c = queue.front();
            queue.pop_front();
            queued[c] = 0;
            if (!relax(c))
              continue;
            for (auto k = table.vertex_neighbors_begin(c);
                 k != table.vertex_neighbors_end(c);
                 ++k)
              if (table.owned[*k] && !queued[*k])
                queue.push_back(*k), queued[*k] = 1;
          }
        // Other ranks' shorter paths arrive through the ghosts.
        std::vector<double> before(distance);
        table.exchange_to_ghosts(distance);
        bool changed = false;
        for (unsigned int c = 0; c < n; ++c)
          if (!table.owned[c] && table.relevant[c] && distance[c] < before[c])
            {
              changed = true;
              for (auto k = table.vertex_neighbors_begin(c);
                   k != table.vertex_neighbors_end(c);
                   ++k)
                if (table.owned[*k] && !queued[*k])
                  queue.push_back(*k), queued[*k] = 1;
            }
        if (!Utilities::MPI::logical_or(changed, table.communicator))
          break;
      }

    // Only a cell the surface is about to reach (half the band) makes the
    // adaptation necessary: p4est's refinement costs about 5 us per cell of
    // the whole grid, so flags farther out wait for the next one. At the
    // set-up, the coarsening below Cell size is needed too.
    // Below Cell size the cells away from the surface coarsen, the air and
    // the deep water (with Criterion = material only cells without points:
    // merging a solid's points would average its deformation), and only
    // into a parent within the box, away from the obstacle, so that a cell
    // never straddles the box's faces or the obstacle's staircase
    // (BackgroundGrid::may_coarsen_into()). The deep water's hanging
    // nodes beside the walls need iMPM's wall-free divergence
    // (doc/adaptivity_and_parallel.md, "Coarse air and deep water").
    const auto coarsens_below_cell_size = [&](const auto &cell) {
      return (criterion == Criterion::free_surface ||
              points.handler.n_particles_in_cell(cell) == 0) &&
             grid.may_coarsen_into(cell->parent());
    };
    bool needed = false;
    for (const unsigned int c : table.owned_cells)
      {
        const auto &cell  = table.cells[c];
        const int   level = grid.refinement_level(cell);
        const double       h     = table.extents[c][0];
        const int minimum_level = std::max(
          grid.static_refinement_levels > 0 &&
              grid.static_refinement_region.value(table.centres[c]) > 0.5
            ? static_cast<int>(grid.static_refinement_levels)
            : coarsest,
          grid.obstacle_level(cell));
        cell->clear_refine_flag();
        cell->clear_coarsen_flag();
        if (level < minimum_level ||
            (level < static_cast<int>(maximum_level) &&
             distance[c] < band_width * h))
          {
            cell->set_refine_flag();
            needed = needed || level < minimum_level ||
                     distance[c] < 0.5 * band_width * h;
          }
        else if (level > minimum_level &&
                 distance[c] > (band_width + 1) * 2 * h &&
                 (level > 0 ? level - 1 >= grid.obstacle_level(cell->parent())
                            : coarsens_below_cell_size(cell)))
          {
            cell->set_coarsen_flag();
            needed = needed || (initial && level <= 0);
          }
      }
    // The solid cells follow the box cells they touch; one coarser than
    // those now needs the adaptation.
    needed = grid.flag_solid_cells(table) || needed;
    return Utilities::MPI::logical_or(needed, table.communicator);
  }

  template <int dim>
  void
  AdaptiveRefinement<dim>::execute(BackgroundGrid<dim> &grid,
                                   CellTable<dim>      &table,
                                   MaterialPoints<dim> &points)
  {
    if constexpr (dim == 1)
      {
        (void)grid;
        (void)table;
        (void)points;
        Assert(false, ExcNotImplemented());
      }
    else
      {
        auto &tria = dynamic_cast<parallel::distributed::Triangulation<dim> &>(
          grid.get_triangulation());
        // One pass of p4est with the points and the cell fields moved
        // along; again while a solid cell is coarser than the box cells it
        // touches (the flags of other ranks' cells arrive only now).
        const auto execute_flags = [&]() {
          CellFieldTransfer<dim> field_transfer(tria);
          field_transfer.prepare_for_coarsening_and_refinement(
            transferred_fields);
          points.handler.prepare_for_coarsening_and_refinement();
          tria.execute_coarsening_and_refinement(); // also repartitions
          points.handler.unpack_after_coarsening_and_refinement();

          field_transfer.unpack();
        };
        execute_flags();
        grid.refine_solid_cells(table, execute_flags);
        grid.setup_dofs();
        ++n_adaptations;
      }
  }

  template <int dim>
  std::pair<unsigned int, unsigned int>
  AdaptiveRefinement<dim>::split_and_merge(const BackgroundGrid<dim> &grid,
                                           CellTable<dim>            &table,
                                           MaterialPoints<dim>       &points,
                                           const double               time)
  {
    using Props                        = ParticleProperties<dim>;
    constexpr unsigned int n_family    = 1u << dim;
    const unsigned int     n           = points.particles_per_cell;
    const unsigned int     n_slots     = Utilities::pow(n, dim);
    const double           split_ratio = 0.6 * n_family;
    const double           merge_ratio = 1.5 / n_family;
    const unsigned int     n_props     = points.n_properties_per_point();

    struct NewPoint
    {
      Point<dim>                                        location;
      std::array<double, Props::max_n_properties>           properties;
      typename Triangulation<dim>::active_cell_iterator cell;
    };
    std::vector<NewPoint> created;
    std::vector<typename Particles::ParticleHandler<dim>::particle_iterator>
                 removed;
    unsigned int n_split_here = 0;

    // A point stays inside the box by a sliver of its spacing.
    const auto clamp = [&](Point<dim> x, const double margin) {
      for (unsigned int d = 0; d < dim; ++d)
        x[d] = std::clamp(x[d],
                          grid.lower_corner[d] + margin,
                          grid.upper_corner[d] - margin);
      return x;
    };

    using iterator =
      typename Particles::ParticleHandler<dim>::particle_iterator;
    std::map<std::pair<unsigned int, int>, std::vector<iterator>> slots;
    for (const auto &cell : grid.get_triangulation().active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        const double regular_volume = cell->measure() / n_slots;
        slots.clear();
        const auto range = points.handler.particles_in_cell(cell);
        for (auto particle = range.begin(); particle != range.end(); ++particle)
          {
            ArrayView<double> props = particle->get_properties();
            const double      ratio = props[Props::volume] / regular_volume;
            if (ratio > split_ratio)
              {
                // 2^dim children at +-1/4 of the spacing: the regular
                // seeding of the finer cell for a regularly seeded point.
                const double spacing = std::pow(props[Props::volume], 1. / dim);
                std::array<double, Props::max_n_properties> child;
                std::copy(props.begin(), props.end(), child.begin());
                // F is the parent's: a split does not deform the material.
                child[Props::mass] /= n_family;
                child[Props::volume] /= n_family;
                const Point<dim> x = particle->get_location();
                for (unsigned int k = 0; k < n_family; ++k)
                  {
                    Tensor<1, dim> offset;
                    for (unsigned int d = 0; d < dim; ++d)
                      offset[d] = ((k >> d) & 1 ? 0.25 : -0.25) * spacing;
                    std::array<double, Props::max_n_properties> p = child;
                    for (unsigned int d = 0; d < dim; ++d)
                      p[Props::initial_position + d] += offset[d];
                    const Point<dim> y = clamp(x + offset, 1e-3 * spacing);
                    if (k == 0)
                      {
                        particle->set_location(y);
                        std::copy(p.begin(), p.begin() + n_props, props.begin());
                      }
                    else
                      created.push_back({y, p, cell});
                  }
                ++n_split_here;
              }
            else if (ratio < merge_ratio)
              {
                const Point<dim> xi     = particle->get_reference_location();
                unsigned int     slot   = 0;
                unsigned int     stride = 1;
                for (unsigned int d = 0; d < dim; ++d, stride *= n)
                  slot += std::min(n - 1,
                                   static_cast<unsigned int>(
                                     std::max(0., xi[d]) * n)) *
                          stride;
                slots[{slot,
                       static_cast<int>(
                         std::lround(props[Props::material_id]))}]
                  .push_back(particle);
              }
          }
        for (auto &[key, group] : slots)
          {
            if (group.size() < 2)
              continue;
            // The survivor is the point with the smallest id, so that a
            // tracked point (point displacement) survives where it can.
            std::sort(group.begin(),
                      group.end(),
                      [](const iterator &a, const iterator &b) {
                        return a->get_id() < b->get_id();
                      });
            double                                  mass = 0, volume = 0;
            Tensor<1, dim>                          moment, momentum;
            std::array<double, Props::max_n_properties> sum{};
            for (const auto &p : group)
              {
                const ArrayView<const double> q = p->get_properties();
                const double                  m = q[Props::mass];
                mass += m;
                volume += q[Props::volume];
                for (unsigned int d = 0; d < dim; ++d)
                  {
                    moment[d] += m * p->get_location()[d];
                    momentum[d] += m * q[Props::velocity + d];
                  }
                // The mass-weighted means of the stress, the initial
                // position and F.
                for (unsigned int i = Props::stress; i < n_props; ++i)
                  sum[i] += m * q[i];
              }
            ArrayView<double> props = group[0]->get_properties();
            props[Props::mass]      = mass;
            props[Props::volume]    = volume;
            for (unsigned int d = 0; d < dim; ++d)
              props[Props::velocity + d] = momentum[d] / mass;
            for (unsigned int i = Props::stress; i < n_props; ++i)
              if (i != Props::material_id)
                props[i] = sum[i] / mass;
            Point<dim> centre;
            for (unsigned int d = 0; d < dim; ++d)
              centre[d] = moment[d] / mass;
            group[0]->set_location(centre);
            removed.insert(removed.end(), group.begin() + 1, group.end());
          }
      }
    const unsigned int n_merged_here = removed.size();
    // Collective (it updates the global counts) even with nothing to remove.
    points.handler.remove_particles(removed);

    // Globally unique ids for the new points, after every id in use.
    types::particle_index id =
      points.handler.get_next_free_particle_index() +
      MaterialPoints<dim>::points_on_lower_ranks(created.size(),
                                                 grid.communicator);
    for (const NewPoint &p : created)
      points.handler.insert_particle(
        p.location,
        Point<dim>::unit_vector(0) * 0.5,
        id++,
        p.cell,
        ArrayView<const double>(p.properties.data(), n_props));
    // The global count has changed (the sort does not count again).
    points.handler.update_cached_numbers();
    // New and moved points find their cells (the reference locations of
    // every point are recomputed).
    points.sort_into_cells(grid, table, time);
    n_split += Utilities::MPI::sum(n_split_here, grid.communicator);
    n_merged += Utilities::MPI::sum(n_merged_here, grid.communicator);
    return {n_split_here, n_merged_here};
  }

  template <int dim>
  double
  AdaptiveRefinement<dim>::imbalance(const BackgroundGrid<dim> &grid,
                                     const MaterialPoints<dim> &points) const
  {
    // The partition's own measure: the summed cell weights of each rank,
    // sum_c cell_weight(n_c) = n_cells cell_weight(0) + n_points
    // (cell_weight(1) - cell_weight(0)) since the weight is affine in n_c
    // (exact in integers): no loop over the grid, which cost 2 ms every
    // fifth step of the 2-rank default scene (doc/performance.md).
    Assert(cell_weight(2) - cell_weight(1) == cell_weight(1) - cell_weight(0),
           ExcMessage("imbalance() needs a cell weight affine in n."));
    const MPI_Comm communicator = grid.communicator;
    const auto    *distributed =
      dynamic_cast<const parallel::TriangulationBase<dim> *>(
        &grid.get_triangulation());
    const unsigned int n_cells = distributed != nullptr
                                   ? distributed->n_locally_owned_active_cells()
                                   : grid.get_triangulation().n_active_cells();
    const double       local =
      static_cast<double>(n_cells) * cell_weight(0) +
      static_cast<double>(points.handler.n_locally_owned_particles()) *
        (cell_weight(1) - cell_weight(0));
    const double most = Utilities::MPI::max(local, communicator);
    const double mean = Utilities::MPI::sum(local, communicator) /
                        Utilities::MPI::n_mpi_processes(communicator);
    return mean > 0 ? most / mean : 1.;
  }

  template class AdaptiveRefinement<1>;
  template class AdaptiveRefinement<2>;
  template class AdaptiveRefinement<3>;
} // namespace impm
