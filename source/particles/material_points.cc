#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/grid_tools_cache.h>

#include <impm/core/collective_check.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/materials/bodies.h>
#include <impm/particles/material_points.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

namespace impm
{
  template <int dim>
  MaterialPoints<dim>::MaterialPoints() = default;

  template <int dim>
  void
  MaterialPoints<dim>::declare_body_parameters(ParameterHandler &prm)
  {
    prm.declare_entry(
      "Particle file",
      "",
      Patterns::Anything(),
      "Optional CSV file with a header x[,y[,z]] and one material point "
      "per row. When set, Region is not used and a point's mass is "
      "Density x cell volume / points in its cell. A relative name is "
      "relative to the parameter file's folder.");
    prm.enter_subsection("Region");
    Functions::ParsedFunction<dim>::declare_parameters(prm, 1);
    prm.set("Function expression", "1");
    prm.leave_subsection();
    prm.enter_subsection("Initial velocity");
    Functions::ParsedFunction<dim>::declare_parameters(prm, dim);
    prm.leave_subsection();
  }

  template <int dim>
  void
  MaterialPoints<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material points");
    prm.declare_entry(
      "Particles per cell",
      "2",
      Patterns::Integer(1, 16),
      "Material points per cell and direction for the regular seeding "
      "(so Particles per cell^dim per cell), at reference positions "
      "(i + 1/2) / Particles per cell.");
    prm.declare_entry(
      "Interpolation",
      "MPM",
      Patterns::Selection("MPM|GIMP"),
      "Particle-grid interpolation: MPM = the standard point "
      "(Dirac) characteristic function with Q1 shape functions; GIMP = "
      "uGIMP (seed 1 eq. 8, 10), each point a box of half the initial "
      "point spacing, on a grid without Static or Adaptive refinement: "
      "iGIMP and WCGIMP for the fluid methods, and for Method = explicit "
      "with the original critical time step formula (doc/"
      "solids_and_fsi.md).");
    declare_body_parameters(prm);
    prm.leave_subsection();
    prm.enter_subsection("Bodies");
    for (unsigned int k = 0; k < Bodies<dim>::max_n_bodies; ++k)
      {
        prm.enter_subsection("Body " + std::to_string(k));
        prm.enter_subsection("Material points");
        declare_body_parameters(prm);
        prm.leave_subsection();
        prm.leave_subsection();
      }
    prm.leave_subsection();
  }

  template <int dim>
  void
  MaterialPoints<dim>::parse_parameters(ParameterHandler  &prm,
                                        const std::string &input_directory)
  {
    prm.enter_subsection("Material points");
    particles_per_cell = prm.get_integer("Particles per cell");
    gimp               = prm.get("Interpolation") == "GIMP";
    prm.leave_subsection();
    const unsigned int n_set = Bodies<dim>::n_bodies_set(prm);
    bodies.clear();
    for (unsigned int k = 0; k < std::max(n_set, 1u); ++k)
      {
        auto body = std::make_unique<BodySeeding>();
        body->prefix = Bodies<dim>::parameter_prefix(n_set, k) + "Material points";
        auto path = Bodies<dim>::subsection_path(n_set, k);
        path.push_back("Material points");
        const SubsectionScope subsection(prm, path);
        body->particle_file = prm.get("Particle file");
        if (!body->particle_file.empty() && body->particle_file[0] != '/')
          body->particle_file = input_directory + "/" + body->particle_file;
        prm.enter_subsection("Region");
        body->region_expression =
          parse_function(body->region, prm, body->prefix + "/Region");
        prm.leave_subsection();
        prm.enter_subsection("Initial velocity");
        body->initial_velocity_expression =
          parse_function(body->initial_velocity,
                         prm,
                         body->prefix + "/Initial velocity");
        prm.leave_subsection();
        bodies.push_back(std::move(body));
      }
  }

  template <int dim>
  void
  MaterialPoints<dim>::set_initial_properties(ArrayView<double> properties,
                                              const Point<dim> &position,
                                              const double      mass,
                                              const double      density,
                                              const unsigned int body) const
  {
    const BodySeeding &seeding = *bodies[body];
    std::fill(properties.begin(), properties.end(), 0.0);
    properties[Props::mass]        = mass;
    properties[Props::volume]      = mass / density;
    properties[Props::material_id] = body;
    for (unsigned int d = 0; d < dim; ++d)
      {
        properties[Props::velocity + d] =
          seeding.initial_velocity.value(position, d);
        require_finite_value(seeding.prefix + "/Initial velocity",
                             seeding.initial_velocity_expression,
                             position,
                             properties[Props::velocity + d]);
        properties[Props::initial_position + d] = position[d];
      }
    if (with_deformation_gradient)
      for (unsigned int d = 0; d < dim; ++d)
        properties[Props::deformation_gradient + d * dim + d] = 1; // F = I
  }

  template <int dim>
  void
  MaterialPoints<dim>::initialize(const BackgroundGrid<dim> &grid)
  {
    if (handler_initialized)
      return;
    handler_initialized = true;
    handler.initialize(grid.get_triangulation(),
                       grid.mapping,
                       n_properties_per_point());
  }

  template <int dim>
  void
  MaterialPoints<dim>::seed(const BackgroundGrid<dim> &grid,
                            const std::vector<double> &densities)
  {
    AssertDimension(densities.size(), bodies.size());
    initialize(grid);
    handler.clear_particles(); // seeding again on a refined grid

    unsigned long long n_seeded = 0;
    for (unsigned int k = 0; k < bodies.size(); ++k)
      {
        const BodySeeding       &body = *bodies[k];
        const unsigned long long n =
          body.particle_file.empty() ?
            seed_regular(grid, k, densities[k], n_seeded) :
            seed_from_file(grid, k, densities[k], n_seeded);
        if (n == 0)
          throw InputError(
            body.particle_file.empty() ?
              body.prefix + "/Region/Function expression = " +
                body.region_expression +
                " contains no material point: it is > 0.5 at none of the "
                "regular seeding positions inside the Grid box" +
                (k + 1 < bodies.size() ?
                   " that no body of a higher number has." :
                   ".") :
              body.prefix + "/Particle file = " + body.particle_file +
                " has no point inside the Grid box.");
        n_seeded += n;
      }
    handler.update_cached_numbers();
  }

  template <int dim>
  unsigned int
  MaterialPoints<dim>::expected_points(
    const BackgroundGrid<dim>                              &grid,
    const typename Triangulation<dim>::cell_iterator &cell) const
  {
    if (grid.is_solid(cell))
      return 0;
    const Point<dim> centre = cell->center();
    for (const auto &body : bodies)
      if (body->particle_file.empty() && body->region.value(centre) > 0.5)
        return Utilities::pow(particles_per_cell, dim);
    return 0;
  }

  template <int dim>
  bool
  MaterialPoints<dim>::claimed_by_later_body(const unsigned int body,
                                             const Point<dim>  &position) const
  {
    for (unsigned int k = body + 1; k < bodies.size(); ++k)
      if (bodies[k]->particle_file.empty() &&
          bodies[k]->region.value(position) > 0.5)
        return true;
    return false;
  }

  template <int dim>
  unsigned long long
  MaterialPoints<dim>::points_on_lower_ranks(const unsigned long long n_local,
                                             const MPI_Comm communicator)
  {
    unsigned long long offset = 0;
    MPI_Exscan(&n_local,
               &offset,
               1,
               MPI_UNSIGNED_LONG_LONG,
               MPI_SUM,
               communicator);
    // MPI leaves rank 0's result undefined.
    return Utilities::MPI::this_mpi_process(communicator) == 0 ? 0 : offset;
  }

  template <int dim>
  unsigned long long
  MaterialPoints<dim>::seed_regular(const BackgroundGrid<dim> &grid,
                                    const unsigned int         body,
                                    const double               density,
                                    const unsigned long long   first_id)
  {
    const BodySeeding &seeding = *bodies[body];
    const unsigned int n          = particles_per_cell;
    const unsigned int n_per_cell = Utilities::pow(n, dim);

    // Pass 1: the positions, so that ids can be numbered without gaps.
    std::vector<
      std::pair<typename Triangulation<dim>::active_cell_iterator, Point<dim>>>
      seeds;
    collective_check<InputError>(grid.communicator, [&]() {
      for (const auto &cell : grid.get_triangulation().active_cell_iterators())
        if (cell->is_locally_owned() && !grid.is_solid(cell))
          for (unsigned int k = 0; k < n_per_cell; ++k)
            {
              Point<dim>   reference;
              unsigned int rest = k;
              for (unsigned int d = 0; d < dim; ++d, rest /= n)
                reference[d] = (rest % n + 0.5) / n;
              const Point<dim> position =
                grid.mapping.transform_unit_to_real_cell(cell, reference);
              const double inside = seeding.region.value(position);
              require_finite_value(seeding.prefix + "/Region",
                                   seeding.region_expression,
                                   position,
                                   inside);
              if (inside > 0.5 && !claimed_by_later_body(body, position))
                seeds.emplace_back(cell, reference);
            }
    });

    unsigned long long offset =
      first_id + points_on_lower_ranks(seeds.size(), grid.communicator);

    std::vector<double> properties(n_properties_per_point());
    collective_check<InputError>(grid.communicator, [&]() {
      for (const auto &[cell, reference] : seeds)
        {
          const Point<dim> position =
            grid.mapping.transform_unit_to_real_cell(cell, reference);
          set_initial_properties(make_array_view(properties),
                                 position,
                                 density * cell->measure() / n_per_cell,
                                 density,
                                 body);
          handler.insert_particle(position,
                                  reference,
                                  offset++,
                                  cell,
                                  make_array_view(properties));
        }
    });
    return Utilities::MPI::sum<unsigned long long>(seeds.size(),
                                                   grid.communicator);
  }

  template <int dim>
  unsigned long long
  MaterialPoints<dim>::seed_from_file(const BackgroundGrid<dim> &grid,
                                      const unsigned int         body,
                                      const double               density,
                                      const unsigned long long   first_id)
  {
    const std::string &particle_file = bodies[body]->particle_file;
    const std::string  prefix        = bodies[body]->prefix;
    std::ifstream in(particle_file);
    if (!in)
      throw InputError(prefix + "/Particle file = " + particle_file +
                       " cannot be read.");
    std::string line;
    // A file written on Windows ends its lines with CR LF.
    const auto read_line = [&in, &line]() {
      if (!std::getline(in, line))
        return false;
      if (!line.empty() && line.back() == '\r')
        line.pop_back();
      return true;
    };
    read_line();
    const std::vector<std::string> header  = Utilities::split_string_list(line);
    static const char             *names[] = {"x", "y", "z"};
    bool                           header_ok = header.size() == dim;
    for (unsigned int d = 0; header_ok && d < dim; ++d)
      header_ok = header[d] == names[d];
    if (!header_ok)
      throw InputError(
        prefix + "/Particle file = " + particle_file + ": line 1 is <" +
        line + ">; Dimension = " + std::to_string(dim) + " needs the header " +
        (dim == 1 ? "x" : (dim == 2 ? "x,y" : "x,y,z")) + ".");
    std::vector<Point<dim>> points;
    unsigned int            line_number = 1;
    while (read_line())
      {
        ++line_number;
        const std::string row = Utilities::trim(line);
        if (row.empty())
          continue;
        // split_string_list drops a last empty field: "1,2," would pass.
        const std::vector<std::string> fields =
          Utilities::split_string_list(row);
        Point<dim> p;
        bool       ok = fields.size() == dim && row.back() != ',';
        for (unsigned int d = 0; ok && d < dim; ++d)
          {
            std::istringstream value(fields[d]);
            ok = static_cast<bool>(value >> p[d]) && value.eof();
          }
        if (!ok)
          throw InputError(prefix + "/Particle file = " + particle_file +
                           ", line " + std::to_string(line_number) + ": <" +
                           line + "> is not " + std::to_string(dim) +
                           " comma-separated numbers.");
        // A point outside the box would find no cell and be dropped
        // silently.
        if (!grid.box_contains(p))
          {
            std::ostringstream box;
            box << "(" << grid.lower_corner << ") to (" << grid.upper_corner
                << ")";
            throw InputError(prefix + "/Particle file = " +
                             particle_file + ", line " +
                             std::to_string(line_number) + ": <" + line +
                             "> lies outside the box " + box.str() +
                             " (Grid/Lower corner, Upper corner); every point "
                             "must lie inside it.");
          }
        points.push_back(p);
      }

    // Locate every point; keep those in locally owned cells. Ids are the row
    // numbers, so they are the same on any number of ranks.
    GridTools::Cache<dim> cache(grid.get_triangulation(), grid.mapping);
    const auto  locations = GridTools::compute_point_locations(cache, points);
    const auto &cells     = std::get<0>(locations);
    const auto &qpoints   = std::get<1>(locations);
    const auto &indices   = std::get<2>(locations);

    std::vector<double> properties(n_properties_per_point());
    collective_check<InputError>(grid.communicator, [&]() {
      for (unsigned int c = 0; c < cells.size(); ++c)
        if (cells[c]->is_locally_owned())
          {
            if (grid.is_solid(cells[c]))
              {
                std::ostringstream where;
                where << points[indices[c][0]];
                throw InputError(
                  prefix + "/Particle file = " + particle_file +
                  ": point " + std::to_string(indices[c][0] + 1) + " at (" +
                  where.str() +
                  ") lies in a solid cell of Grid/Obstacle; the material "
                  "must lie outside the obstacle.");
              }
            const double mass =
              density * cells[c]->measure() / indices[c].size();
            for (unsigned int q = 0; q < indices[c].size(); ++q)
              {
                const Point<dim> &position = points[indices[c][q]];
                set_initial_properties(make_array_view(properties),
                                       position,
                                       mass,
                                       density,
                                       body);
                handler.insert_particle(position,
                                        qpoints[c][q],
                                        first_id + indices[c][q],
                                        cells[c],
                                        make_array_view(properties));
              }
          }
    });
    return points.size();
  }

  template <int dim>
  void
  MaterialPoints<dim>::sort_into_cells(const BackgroundGrid<dim> &grid,
                                       CellTable<dim>            &table,
                                       const double               time)
  {
    // On the Cartesian grid a point's reference location is (x - lower) /
    // extent, and a point that left its cell is in one of the cells that
    // share a vertex with it (the time step keeps it within a cell). This
    // replaces the mapping inversions of ParticleHandler's general sort
    // (sort_particles_into_subdomains_and_cells), which bounded the step.
    table.update(grid);
    std::vector<particle_iterator> leaving;
    for (const unsigned int c : occupied_cells())
      {
        const auto range = handler.particles_in_cell(table.cells[c]);
        for (auto p = range.begin(); p != range.end(); ++p)
          if (!locate_in_cell(*p, table.lower[c], table.extents[c]))
            leaving.push_back(p);
      }
    relocate(grid, table, time, leaving);
  }

  template <int dim>
  void
  MaterialPoints<dim>::compact(const CellTable<dim> &table)
  {
    // The points are copied out cell by cell and inserted again into the
    // emptied handler: its property pool starts afresh once every slot is
    // released and hands out slots in the order of insertion. This visits
    // the cells with points only; ParticleHandler's own sort
    // (sort_particles_into_subdomains_and_cells, which also reorders the
    // pool) visits every cell of the grid, and a scene in empty space paid
    // for that.
    const std::vector<unsigned int>    cells = occupied_cells();
    const std::size_t                  n = handler.n_locally_owned_particles();
    std::vector<unsigned int>          count;
    std::vector<types::particle_index> ids;
    std::vector<Point<dim>>            locations, references;
    std::vector<double>                properties;
    count.reserve(cells.size());
    ids.reserve(n);
    locations.reserve(n);
    references.reserve(n);
    const unsigned int n_props = n_properties_per_point();
    properties.reserve(n * n_props);
    for (const unsigned int c : cells)
      {
        count.push_back(0);
        for (const auto &p : handler.particles_in_cell(table.cells[c]))
          {
            ++count.back();
            ids.push_back(p.get_id());
            locations.push_back(p.get_location());
            references.push_back(p.get_reference_location());
            const auto props = p.get_properties();
            properties.insert(properties.end(), props.begin(), props.end());
          }
      }
    handler.clear_particles();
    handler.get_property_pool().reserve(ids.size());
    std::size_t i = 0;
    for (std::size_t j = 0; j < cells.size(); ++j)
      for (unsigned int k = 0; k < count[j]; ++k, ++i)
        handler.insert_particle(
          locations[i],
          references[i],
          ids[i],
          table.cells[cells[j]],
          ArrayView<const double>(properties.data() + i * n_props, n_props));
    handler.update_cached_numbers();
  }

  template <int dim>
  std::vector<unsigned int>
  MaterialPoints<dim>::occupied_cells() const
  {
    std::vector<unsigned int> cells;
    // The handler keeps one entry per non-empty cell; the end of a cell's
    // range is the first point of the next one.
    const auto walk = [&](auto p, const auto end) {
      while (p != end)
        {
          const auto cell = p->get_surrounding_cell();
          cells.push_back(cell->active_cell_index());
          p = handler.particles_in_cell(cell).end();
        }
    };
    walk(handler.begin(), handler.end());
    // The handler's list is in cell order after its own sort; insertions
    // into empty cells since then may break that order.
    if (!std::is_sorted(cells.begin(), cells.end()))
      std::sort(cells.begin(), cells.end());
    return cells;
  }

  template <int dim>
  void
  MaterialPoints<dim>::relocate(const BackgroundGrid<dim>      &grid,
                                const CellTable<dim>           &table,
                                const double                    time,
                                std::vector<particle_iterator> &leaving)
  {
    std::ostringstream failure;
    unsigned long long removed = 0; // through open faces
    struct Move
    {
      unsigned int cell; // CellTable index of the new cell
      std::size_t  data; // offset of id, location and properties in buffer
    };
    std::vector<Move>   moves;
    std::vector<double> buffer; // id, location, properties per moved point
    std::map<unsigned int, std::vector<double>> to_rank;
    const unsigned int n_props = n_properties_per_point();
    const unsigned int n_data  = 1 + dim + n_props;
    const auto         pack   = [&](std::vector<double>     &out,
                          const particle_iterator &p) {
      out.push_back(static_cast<double>(p->get_id()));
      const Point<dim> &x = p->get_location();
      for (unsigned int d = 0; d < dim; ++d)
        out.push_back(x[d]);
      const auto props = p->get_properties();
      out.insert(out.end(), props.begin(), props.end());
    };

    for (const particle_iterator &p : leaving)
      {
        const Point<dim>  &x = p->get_location();
        const unsigned int c = p->get_surrounding_cell()->active_cell_index();
        int                k = table.find_near(c, x);
        // Rarely farther (a fixed time step, a coarse cell beside fine
        // ones): the cells around the cells around it.
        for (auto n = table.vertex_neighbors_begin(c);
             k < 0 && n != table.vertex_neighbors_end(c);
             ++n)
          k = table.find_near(*n, x);
        if (k < 0 && grid.box_contains(x) && grid.obstacle.contains(x))
          {
            // The obstacle's walls are not crossed, as the box's are not
            // (the G2P clamps at those): the point stops at the nearest
            // point of the cell it left (doc/geometry.md).
            Point<dim> stopped;
            for (unsigned int d = 0; d < dim; ++d)
              stopped[d] =
                std::clamp(x[d],
                           table.lower[c][d],
                           table.lower[c][d] + table.extents[c][d]);
            particle_iterator point = p;
            point->set_location(stopped);
            k = c;
            ++n_stopped_at_obstacle;
          }
        if (k >= 0 && table.owned[k])
          {
            moves.push_back({static_cast<unsigned int>(k), buffer.size()});
            pack(buffer, p);
          }
        else if (k >= 0 && table.relevant[k])
          {
            // A ghost cell: the point goes to its owner, with the cell.
            auto      &out = to_rank[table.cells[k]->subdomain_id()];
            const auto id  = table.cells[k]->id().template to_binary<dim>();
            out.insert(out.end(), id.begin(), id.end());
            pack(out, p);
          }
        else if (!grid.box_contains(x))
          {
            const unsigned int face = grid.exit_face(x);
            // An inflow face whose velocity points out of the box is an
            // outlet at that velocity (doc/geometry.md, "Inflow").
            if (grid.boundary_types[face] != BoundaryType::open &&
                grid.boundary_types[face] != BoundaryType::inflow)
              failure << "material point " << p->get_id() << " at (" << x
                      << ") left the domain through the "
                      << BackgroundGrid<dim>::face_name(face)
                      << " boundary (type '"
                      << boundary_type_name(grid.boundary_types[face])
                      << "', only 'open' and 'inflow' let material out) at "
                         "time "
                      << time << ". ";
            else
              ++removed;
          }
        else
          failure << "material point " << p->get_id() << " at (" << x
                  << ") moved more than one cell beyond "
                  << (k >= 0 ? "its rank's region" : "its cell") << " at time "
                  << time << "; reduce the time step. ";
      }

    // One by one, the last first (the iterators before it stay valid):
    // ParticleHandler::remove_particles ends in update_cached_numbers(),
    // which rebuilds its list of cells over every cell of the grid once a
    // point entered an empty cell, and so made the sort's cost follow the
    // box, not the points (doc/performance.md). The local count is kept by
    // remove_particle and insert_particle; the global one changes only by
    // the points that left through open faces.
    for (auto p = leaving.rbegin(); p != leaving.rend(); ++p)
      handler.remove_particle(*p);
    const auto insert = [&](const unsigned int c, const double *data) {
      Point<dim> x, xi;
      for (unsigned int d = 0; d < dim; ++d)
        {
          x[d]  = data[1 + d];
          xi[d] = (x[d] - table.lower[c][d]) / table.extents[c][d];
        }
      handler.insert_particle(x,
                              xi,
                              static_cast<types::particle_index>(data[0]),
                              table.cells[c],
                              ArrayView<const double>(data + 1 + dim,
                                                      n_props));
    };
    for (const Move &m : moves)
      insert(m.cell, buffer.data() + m.data);
    // The sort's one reduction (issue 21, item 3): the points removed
    // through open faces, those that changed cells (for the compaction
    // below), whether any crosses ranks (the exchange, itself collective,
    // runs only then) and whether any failed.
    const std::vector<unsigned long long> local = {
      removed,
      leaving.size(),
      to_rank.empty() ? 0ull : 1ull,
      failure.str().empty() ? 0ull : 1ull};
    std::vector<unsigned long long> everywhere(local.size());
    Utilities::MPI::sum(local, grid.communicator, everywhere);
    if (everywhere[2] > 0)
      {
        const auto received =
          Utilities::MPI::some_to_some(grid.communicator, to_rank);
        constexpr unsigned int n_id = 4; // CellId::to_binary<dim>()
        for (const auto &[rank, data] : received)
          for (std::size_t i = 0; i + n_id + n_data <= data.size();
               i += n_id + n_data)
            {
              CellId::binary_type binary;
              for (unsigned int j = 0; j < n_id; ++j)
                binary[j] = static_cast<unsigned int>(data[i + j]);
              const auto cell =
                grid.get_triangulation().create_cell_iterator(CellId(binary));
              insert(cell->active_cell_index(), data.data() + i + n_id);
            }
      }
    const unsigned long long removed_everywhere = everywhere[0];
    if (removed_everywhere > 0)
      handler.update_cached_numbers();

    // Without compaction the particle loops of
    // benchmarks/explicit_3d.prm were 2.7 times slower after 100 steps. A
    // compaction costs about a step's particle pass, so it runs once a
    // quarter of the points moved. (Counted over all ranks: a checkpoint
    // restores the count, so that a resumed run compacts at the same steps.)
    moved_since_compaction += everywhere[1];
    if (moved_since_compaction > 0.25 * handler.n_global_particles())
      {
        compact(table);
        moved_since_compaction = 0;
      }

    n_removed_total += removed_everywhere;
    // The messages are gathered only when there is one: the gather of
    // strings costs more than the rest of the sort of a small scene.
    if (everywhere[3] > 0)
      {
        const std::vector<std::string> messages =
          Utilities::MPI::all_gather(grid.communicator, failure.str());
        std::string all;
        for (const auto &m : messages)
          all += m;
        throw RunFailure(all);
      }
  }

  template class MaterialPoints<1>;
  template class MaterialPoints<2>;
  template class MaterialPoints<3>;
} // namespace impm
