#include <deal.II/base/mpi.h>

#include <impm/level_set.h>
#include <impm/particle_properties.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace impm
{
  namespace
  {
    /// Euclidean distance from @p x to the box of half-length @p l at @p c.
    template <int dim>
    inline double
    distance_to_box(const Point<dim> &x, const Point<dim> &c, const double l)
    {
      double sum = 0;
      for (unsigned int d = 0; d < dim; ++d)
        {
          const double outside = std::abs(x[d] - c[d]) - l;
          if (outside > 0)
            sum += outside * outside;
        }
      return std::sqrt(sum);
    }

    /// The Godunov upwind solution u of sum_k ((u - a_k)^+ / h_k)^2 = 1.
    template <int dim>
    inline double
    godunov_update(std::array<std::pair<double, double>, dim> a_h,
                   const unsigned int                          n)
    {
      if constexpr (dim == 1)
        return a_h[0].first + a_h[0].second;
      // Insertion sort of the (at most dim) pairs by value.
      for (unsigned int i = 1; i < n && i < dim; ++i)
        for (unsigned int j = i; j > 0 && a_h[j].first < a_h[j - 1].first; --j)
          std::swap(a_h[j], a_h[j - 1]);
      double u = a_h[0].first + a_h[0].second;
      double s0 = 0, s1 = 0, s2 = 0; // sums of 1/h^2, a/h^2, a^2/h^2
      for (unsigned int m = 0; m < n && m < dim; ++m)
        {
          if (m > 0 && u <= a_h[m].first)
            break;
          const double w = 1. / (a_h[m].second * a_h[m].second);
          s0 += w;
          s1 += w * a_h[m].first;
          s2 += w * a_h[m].first * a_h[m].first;
          const double discriminant = s1 * s1 - s0 * (s2 - 1);
          if (discriminant < 0)
            break;
          u = (s1 + std::sqrt(discriminant)) / s0;
        }
      return u;
    }
  } // namespace

  template <int dim>
  void
  LevelSet<dim>::compute(const CellTable<dim> &table,
                         MaterialPoints<dim>  &points)
  {
    using Props                 = ParticleProperties<dim>;
    const unsigned int n        = table.n_cells();
    constexpr double   infinity = std::numeric_limits<double>::infinity();

    // 1. Distance from the centres to the union of the particle domains.
    std::vector<double> d(n, infinity);
    if (Utilities::MPI::n_mpi_processes(table.communicator) > 1)
      points.handler.exchange_ghost_particles();
    const double exponent = 1. / dim;
    for (unsigned int k = 0; k < n; ++k)
      {
        if (!table.relevant[k] ||
            points.handler.n_particles_in_cell(table.cells[k]) == 0)
          continue;
        for (const auto &particle :
             points.handler.particles_in_cell(table.cells[k]))
          {
            const Point<dim> x = particle.get_location();
            const double     l =
              0.5 * std::pow(particle.get_properties()[Props::volume], exponent);
            for (auto c = table.vertex_neighbors_begin(k);
                 c != table.vertex_neighbors_end(k);
                 ++c)
              d[*c] = std::min(d[*c], distance_to_box(table.centres[*c], x, l));
          }
      }

    // Cells beyond the vertex neighbours of any particle: d from the
    // eikonal |grad d| = 1, swept outwards from the cells with d.
    std::array<std::pair<double, double>, dim> a_h;
    const auto upwind = [&](const unsigned int k, const std::vector<double> &f) {
      std::array<double, dim> a, h;
      a.fill(infinity);
      h.fill(1.);
      for (auto face = table.faces_begin(k); face != table.faces_end(k); ++face)
        if (face->neighbor >= 0 && std::isfinite(f[face->neighbor]) &&
            f[face->neighbor] < a[face->direction])
          {
            a[face->direction] = f[face->neighbor];
            h[face->direction] = face->distance;
          }
      unsigned int m = 0;
      for (unsigned int e = 0; e < dim; ++e)
        if (a[e] < infinity)
          a_h[m++] = {a[e], h[e]};
      return m > 0 ? godunov_update<dim>(a_h, m) : infinity;
    };
    table.exchange_to_ghosts(d);
    std::vector<unsigned char> known(n);
    for (unsigned int k = 0; k < n; ++k)
      known[k] = std::isfinite(d[k]);
    for (unsigned int sweep = 0; sweep < 2; ++sweep)
      {
        for (const unsigned int k : table.owned_cells)
          if (!known[k])
            d[k] = std::min(d[k], upwind(k, d));
        table.exchange_to_ghosts(d);
      }

    // 2. Depth u = -psi into the covering set {d < r}: fixed outside it,
    //    swept inwards (forward and backward orders alternate).
    // One closing radius for all cells (u of cells with different r would
    // not compare): half the finest cell edge.
    double r_min = infinity;
    for (const unsigned int k : table.owned_cells)
      r_min = std::min(r_min,
                       0.5 * *std::min_element(table.extents[k].begin(),
                                               table.extents[k].end()));
    r_min = Utilities::MPI::min(r_min, table.communicator);
    std::vector<double> u(n, infinity), r(n, r_min);
    for (unsigned int k = 0; k < n; ++k)
      if (table.relevant[k])
        {
          if (d[k] >= r[k])
            u[k] = std::isfinite(d[k]) ? r[k] - d[k] : -infinity;
        }
    for (unsigned int sweep = 0; sweep < n_sweeps; ++sweep)
      {
        const unsigned int n_owned = table.owned_cells.size();
        for (unsigned int i = 0; i < n_owned; ++i)
          {
            const unsigned int k =
              table.owned_cells[sweep % 2 == 0 ? i : n_owned - 1 - i];
            if (!(d[k] < r[k]))
              continue;
            u[k] = std::min(u[k], upwind(k, u));
          }
        table.exchange_to_ghosts(u);
      }

    // 3. phi = psi + r; cells the band did not reach lie deep inside.
    phi.assign(n, 0.);
    type.assign(n, CellType::air);
    for (unsigned int k = 0; k < n; ++k)
      {
        if (!table.relevant[k])
          continue;
        if (d[k] >= r[k])
          phi[k] = std::isfinite(d[k]) ? d[k] : 4 * r[k];
        else
          phi[k] = std::isfinite(u[k]) ? r[k] - u[k] : -4 * r[k];
        type[k] = phi[k] < 0 ? CellType::fluid : CellType::air;
      }
  }

  template class LevelSet<1>;
  template class LevelSet<2>;
  template class LevelSet<3>;
} // namespace impm
