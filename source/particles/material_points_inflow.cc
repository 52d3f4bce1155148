// MaterialPoints: the material that enters through the inflow faces
// (doc/geometry.md, "Inflow").
#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/particles/material_points.h>

#include <sstream>

namespace impm
{
  template <int dim>
  void
  MaterialPoints<dim>::inject(BackgroundGrid<dim>       &grid,
                              CellTable<dim>            &table,
                              const double               time,
                              const double               dt,
                              const double               density)
  {
    Inflow<dim> &inflow = grid.inflow;
    table.update(grid);
    // Which cell's face holds each site: visited once per grid change.
    if (site_cells_generation != table.generation)
      {
        site_cells.assign(inflow.n_faces(), {});
        for (unsigned int i = 0; i < inflow.n_faces(); ++i)
          {
            site_cells[i].assign(inflow.n_sites(i), -1);
            const unsigned int face = inflow.face_number(i);
            for (unsigned int c = 0; c < table.n_cells(); ++c)
              if (table.relevant[c])
                for (auto f = table.faces_begin(c); f != table.faces_end(c);
                     ++f)
                  if (f->neighbor < 0 && f->boundary_id == face)
                    {
                      Point<dim> hi = table.lower[c];
                      for (unsigned int d = 0; d < dim; ++d)
                        hi[d] += table.extents[c][d];
                      inflow.for_each_site_in(i,
                                              table.lower[c],
                                              hi,
                                              [&](const std::size_t site) {
                                                site_cells[i][site] = c;
                                              });
                    }
          }
        site_cells_generation = table.generation;
      }

    const auto new_points =
      inflow.advance(time, dt, [&](const Point<dim> &x) {
        return grid.obstacle.contains(x);
      });
    if (new_points.empty())
      return;

    const double mass = density * Utilities::fixed_power<dim>(inflow.spacing);
    const types::particle_index first_id =
      handler.get_next_free_particle_index();
    std::vector<double> properties(n_properties_per_point());
    std::ostringstream  failure;
    for (std::size_t n = 0; n < new_points.size(); ++n)
      {
        const auto &p  = new_points[n];
        const int   c0 = site_cells[p.face][p.site];
        if (c0 < 0)
          continue; // the site's cell is another rank's
        // The cell whose half-open box holds the point (one cell on every
        // rank, whatever the order of the vertex neighbours there), among
        // the site's cell and two rings of neighbours around it.
        const auto holds = [&](const unsigned int c) {
          if (!table.relevant[c])
            return false;
          for (unsigned int d = 0; d < dim; ++d)
            {
              const double x  = p.location[d];
              const double lo = table.lower[c][d];
              const double hi = lo + table.extents[c][d];
              if (x < lo || x > hi || (x == hi && hi < grid.upper_corner[d]))
                return false;
            }
          return true;
        };
        int k = holds(c0) ? c0 : -1;
        for (auto m = table.vertex_neighbors_begin(c0);
             k < 0 && m != table.vertex_neighbors_end(c0);
             ++m)
          for (auto n = table.vertex_neighbors_begin(*m);
               k < 0 && n != table.vertex_neighbors_end(*m);
               ++n)
            if (holds(*n))
              k = *n;
        if (k < 0)
          {
            if (table.owned[c0])
              failure << "the point injected at (" << p.location
                      << ") through the inflow face "
                      << BackgroundGrid<dim>::face_name(
                           inflow.face_number(p.face))
                      << " at time " << time + dt
                      << " lies beyond the cells next to the face's cell; "
                         "reduce the time step or the refinement at the "
                         "face. ";
            continue;
          }
        if (!table.owned[k])
          continue;
        set_initial_properties(make_array_view(properties),
                               p.location,
                               mass,
                               density,
                               0); // the one body (Bodies: fluid only)
        const Tensor<1, dim> u = inflow.velocity(p.location, time + dt);
        for (unsigned int d = 0; d < dim; ++d)
          properties[Props::velocity + d] = u[d];
        Point<dim> xi;
        for (unsigned int d = 0; d < dim; ++d)
          xi[d] = (p.location[d] - table.lower[k][d]) / table.extents[k][d];
        handler.insert_particle(p.location,
                                xi,
                                first_id + n,
                                table.cells[k],
                                make_array_view(properties));
      }
    // Every rank has the same list: the counts change on all of them.
    handler.update_cached_numbers();
    n_injected_total += new_points.size();
    const std::string message = failure.str();
    if (Utilities::MPI::logical_or(!message.empty(), grid.communicator))
      {
        std::string all;
        for (const auto &m :
             Utilities::MPI::all_gather(grid.communicator, message))
          all += m;
        throw RunFailure(all);
      }
  }

  // The class is instantiated in material_points.cc; this member is
  // defined here.
#define IMPM_INSTANTIATE(dim)                                       \
  template void MaterialPoints<dim>::inject(BackgroundGrid<dim> &, \
                                            CellTable<dim> &,            \
                                            const double,                \
                                            const double,                \
                                            const double);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
