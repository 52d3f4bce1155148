#include <deal.II/base/mpi.h>

#include <impm/free_surface/level_set.h>
#include <impm/particles/particle_properties.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace impm
{
  namespace
  {
    /// The depth below the surface, in finest cell edges, to which phi is
    /// the distance; deeper fluid cells have phi = -depth_limit finest
    /// edges (doc/incompressible_mpm.md, "The level set").
    constexpr double depth_limit = 6;
    /// The layers of vertex neighbours of the cells with points that make
    /// the region (LevelSet::update_region), and the height above the
    /// surface, in finest cell edges, to which phi is the distance: phi =
    /// air_limit finest edges above it and outside the region. A cell
    /// outside the region is n_layers cells from every cell with points, so
    /// at least n_layers finest edges from any point's domain (half-length
    /// at most half a cell): phi = min(distance, air_limit) holds there
    /// too, and phi grows with the distance up to its cap, with no rim at
    /// the region's edge. The cap lies beyond what the curvature's fit reads
    /// in the air (2.4 edges in 2D, 2.7 in 3D): a fourth layer and a cap of
    /// 4 edges gave the static and the cubic drop to the last bit.
    constexpr unsigned char n_layers  = 3;
    constexpr double        air_limit = n_layers;

    /// The squared Euclidean distance from @p x to the box of half-length
    /// @p l at @p c.
    template <int dim>
    inline double
    squared_distance_to_box(const Point<dim> &x,
                            const Point<dim> &c,
                            const double      l)
    {
      double sum = 0;
      for (unsigned int d = 0; d < dim; ++d)
        {
          const double outside = std::abs(x[d] - c[d]) - l;
          if (outside > 0)
            sum += outside * outside;
        }
      return sum;
    }

    /// The Godunov upwind solution u of sum_k ((u - a_k)^+ / h_k)^2 = 1.
    template <int dim>
    inline double
    godunov_update(std::array<std::pair<double, double>, dim> a_h,
                   const unsigned int                         n)
    {
      if constexpr (dim == 1)
        return a_h[0].first + a_h[0].second;
      // Insertion sort of the (at most dim) pairs by value.
      for (unsigned int i = 1; i < n && i < dim; ++i)
        for (unsigned int j = i; j > 0 && a_h[j].first < a_h[j - 1].first; --j)
          std::swap(a_h[j], a_h[j - 1]);
      double u  = a_h[0].first + a_h[0].second;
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

    /// The edge of a cube of volume @p v: sqrt and cbrt, not pow(v, 1/dim),
    /// which was a tenth of the level set's cost.
    template <int dim>
    double
    edge_of_volume(const double v)
    {
      return dim == 1 ? v : dim == 2 ? std::sqrt(v) : std::cbrt(v);
    }
  } // namespace

  template <int dim>
  void
  LevelSet<dim>::update_region(const CellTable<dim> &table,
                               MaterialPoints<dim>  &points)
  {
    using Props               = ParticleProperties<dim>;
    constexpr double infinity = std::numeric_limits<double>::infinity();
    const bool       parallel =
      Utilities::MPI::n_mpi_processes(table.communicator) > 1;
    // A point's domain: its centre and half-length.
    const auto domain_of = [](const auto &particle) {
      return PointDomain{particle.get_location(),
                         0.5 * edge_of_volume<dim>(
                                 particle.get_properties()[Props::volume])};
    };
    // The domains of the points in the ghost cells, from their owners.
    if (parallel)
      table.exchange_bytes_to_ghosts(
        [&](const unsigned int c, std::vector<char> &buffer) {
          for (const auto &particle :
               points.handler.particles_in_cell(table.cells[c]))
            {
              const PointDomain p = domain_of(particle);
              const char *bytes = reinterpret_cast<const char *>(&p);
              buffer.insert(buffer.end(), bytes, bytes + sizeof(p));
            }
        },
        ghost_domain_start,
        ghost_domains);

    // 1. Distance from the centres to the union of the particle domains,
    //    over the points of each cell and its vertex neighbours.
    // d is finite in the last region and the ghost cells only: those are
    // reset, not the whole vector (doc/performance.md, cost follows the
    // fluid); a changed grid fills it anew.
    const unsigned int n = table.n_cells();
    if (d.size() != n || region_generation != table.generation)
      {
        d.assign(n, infinity);
        layer.assign(n, 0);
        candidate.assign(n, 0);
        region.clear();
        region_generation = table.generation;
      }
    else
      {
        for (const unsigned int k : region)
          d[k] = infinity;
        for (const unsigned int k : table.ghost_cells)
          d[k] = infinity;
      }
    // d holds the squared distance until the first layer is known: the
    // square root, taken once per cell, is monotone, so the minimum is the
    // same (to the bit) as the minimum of the distances; and a centre that
    // a domain covers (d = 0, most cells inside the fluid) needs no more.
    std::vector<unsigned int> near; // the cells with d: the first layer
    const auto add_domain = [&](const unsigned int k, const PointDomain &p) {
      for (auto c = table.vertex_neighbors_begin(k);
           c != table.vertex_neighbors_end(k);
           ++c)
        if (d[*c] > 0)
          d[*c] = std::min(d[*c],
                           squared_distance_to_box(table.centres[*c],
                                                   p.centre,
                                                   p.half_length));
    };
    for (const unsigned int k : points.occupied_cells())
      {
        near.insert(near.end(),
                    table.vertex_neighbors_begin(k),
                    table.vertex_neighbors_end(k));
        for (const auto &particle :
             points.handler.particles_in_cell(table.cells[k]))
          add_domain(k, domain_of(particle));
      }
    if (parallel)
      for (const unsigned int k : table.ghost_cells)
        if (ghost_domain_start[k + 1] > ghost_domain_start[k])
          {
            near.insert(near.end(),
                        table.vertex_neighbors_begin(k),
                        table.vertex_neighbors_end(k));
            for (std::size_t b = ghost_domain_start[k];
                 b < ghost_domain_start[k + 1];
                 b += sizeof(PointDomain))
              {
                PointDomain p;
                std::memcpy(&p, ghost_domains.data() + b, sizeof(p));
                add_domain(k, p);
              }
          }
    region.clear();
    // Adds cell k to the region in layer l unless it is in it; true if so.
    const auto add = [&](const unsigned int k, const unsigned char l) {
      if (layer[k] != 0)
        return false;
      layer[k] = l;
      region.push_back(k);
      return true;
    };
    for (const unsigned int k : near)
      if (add(k, 1))
        d[k] = std::sqrt(d[k]);
    // A ghost cell's owner knows all points around it, this rank only
    // those of its ghost cells: the ghosts take their owners' d, which adds
    // the ghost cells next to the other ranks' points (and their
    // neighbours here) to the region.
    table.exchange_to_ghosts(d);
    for (const unsigned int k : table.ghost_cells)
      if (std::isfinite(d[k]))
        add(k, 1);
    // More layers of vertex neighbours. A rank knows every neighbour of
    // its own cells, so it numbers their layers right; the owners' numbers
    // then go to the ghosts before the next layer, and the region is the
    // same on any number of ranks.
    for (unsigned char l = 2; l <= n_layers; ++l)
      {
        const std::size_t previous = region.size();
        for (std::size_t i = 0; i < previous; ++i)
          if (layer[region[i]] == l - 1)
            for (auto k = table.vertex_neighbors_begin(region[i]);
                 k != table.vertex_neighbors_end(region[i]);
                 ++k)
              add(*k, l);
        if (parallel)
          {
            table.exchange_to_ghosts(layer);
            for (const unsigned int k : table.ghost_cells)
              if (layer[k] != 0)
                region.push_back(k);
            std::sort(region.begin(), region.end());
            region.erase(std::unique(region.begin(), region.end()),
                         region.end());
          }
      }
    std::sort(region.begin(), region.end());
    for (const unsigned int k : region)
      layer[k] = 0;
    for (const unsigned int k : table.ghost_cells)
      layer[k] = 0;
    owned_region.clear();
    for (const unsigned int k : region)
      if (table.owned[k])
        owned_region.push_back(k);
  }

  template <int dim>
  template <typename Update>
  unsigned long long
  LevelSet<dim>::solve_to_fixed_point(const CellTable<dim> &table,
                                      std::vector<double>  &f,
                                      const Update         &update)
  {
    // A label-correcting iteration: the candidates next to a finite value
    // first, in the region's order, then a candidate again whenever a face
    // neighbour's value fell, so that the values spread from the known
    // cells as a front. The sweeps over the whole region it replaces took 8
    // (distance) and 16 (depth) passes on a graded grid (doc/performance.md).
    std::vector<unsigned int> &queue = scratch_queue;
    queue.clear();
    for (const unsigned int k : owned_region)
      if (candidate[k])
        for (auto face = table.faces_begin(k); face != table.faces_end(k);
             ++face)
          if (face->neighbor >= 0 && std::isfinite(f[face->neighbor]))
            {
              queue.push_back(k), candidate[k] = 2;
              break;
            }
    const auto wake_neighbours = [&](const unsigned int j) {
      for (auto face = table.faces_begin(j); face != table.faces_end(j);
           ++face)
        if (face->neighbor >= 0 && candidate[face->neighbor] == 1)
          {
            queue.push_back(face->neighbor);
            candidate[face->neighbor] = 2;
          }
    };
    unsigned long long n_updates = 0;
    std::vector<double> before;
    while (true)
      {
        for (std::size_t i = 0; i < queue.size(); ++i)
          {
            const unsigned int k = queue[i];
            candidate[k]         = 1;
            ++n_updates;
            const double v = update(k);
            if (v < f[k])
              {
                f[k] = v;
                wake_neighbours(k);
              }
          }
        queue.clear();
        // Other ranks' values arrive through the ghosts; a ghost whose
        // value fell wakes its owned neighbours.
        if (Utilities::MPI::n_mpi_processes(table.communicator) == 1)
          break;
        before.resize(table.ghost_cells.size());
        for (std::size_t i = 0; i < table.ghost_cells.size(); ++i)
          before[i] = f[table.ghost_cells[i]];
        table.exchange_to_ghosts(f);
        for (std::size_t i = 0; i < table.ghost_cells.size(); ++i)
          if (f[table.ghost_cells[i]] < before[i])
            wake_neighbours(table.ghost_cells[i]);
        if (!Utilities::MPI::logical_or(!queue.empty(), table.communicator))
          break;
      }
    for (const unsigned int k : owned_region)
      candidate[k] = 0;
    return n_updates;
  }

  template <int dim>
  void
  LevelSet<dim>::compute(const CellTable<dim> &table,
                         MaterialPoints<dim>  &points)
  {
    const unsigned int n        = table.n_cells();
    constexpr double   infinity = std::numeric_limits<double>::infinity();
    // u, phi and the type differ from their values outside in the last
    // region and the ghost cells only: those are reset; a changed grid
    // fills them anew below.
    const bool fresh = phi.size() != n || u.size() != n ||
                       type.size() != n || fill_generation != table.generation;
    if (!fresh)
      {
        const auto reset = [&](const unsigned int k) {
          u[k]    = infinity;
          phi[k]  = air_limit * 2 * r_min;
          type[k] = CellType::air;
        };
        for (const unsigned int k : region)
          reset(k);
        for (const unsigned int k : table.ghost_cells)
          reset(k);
      }
    ++n_computes;
    update_region(table, points); // and d in its first layer
    // The loops below visit the region's cells only; the vectors are
    // filled, not visited, outside it.

    // One closing radius for all cells (u of cells with different r would
    // not compare): half the finest cell edge.
    if (r_generation != table.generation)
      {
        r_min = infinity;
        for (const unsigned int k : table.owned_cells)
          r_min = std::min(r_min,
                           0.5 * *std::min_element(table.extents[k].begin(),
                                                   table.extents[k].end()));
        r_min        = Utilities::MPI::min(r_min, table.communicator);
        r_generation = table.generation;
      }
    const double r = r_min;
    const double cap = air_limit * 2 * r; // phi's cap in the air

    // The first layer's d is the distance to the points of the cell's
    // vertex neighbours only, an upper bound of the distance to all points
    // (exact where the nearest point is among them). The triangle
    // inequality d_k <= d_j + |x_k - x_j| over the faces lowers the cells
    // whose nearest point lies further out (at a sparse front: a jump of
    // 1.1 edges across a face), and never below the distance.
    for (const unsigned int k : owned_region)
      if (std::isfinite(d[k]))
        candidate[k] = 1;
    n_distance_updates +=
      solve_to_fixed_point(table, d, [&](const unsigned int k) {
        double v = infinity;
        for (auto face = table.faces_begin(k); face != table.faces_end(k);
             ++face)
          if (face->neighbor >= 0)
            v = std::min(v, d[face->neighbor] + face->distance);
        return v;
      });

    // The rest of the region: d from the eikonal |grad d| = 1, swept
    // outwards from the cells with d.
    std::array<std::pair<double, double>, dim> a_h;
    const auto upwind = [&](const unsigned int         k,
                            const std::vector<double> &f) {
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
    // To the fixed point, as the depth below (any order of the cells, so
    // any partition, gives the same d): the cells not yet known, updated
    // from a queue of those whose neighbours changed.
    for (const unsigned int k : owned_region)
      if (!std::isfinite(d[k]))
        candidate[k] = 1;
    n_distance_updates += solve_to_fixed_point(
      table, d, [&](const unsigned int k) { return upwind(k, d); });

    // 2. Depth u = -psi into the covering set {d < r}: fixed outside it,
    //    swept inwards (forward and backward orders alternate).
    if (fresh)
      {
        u.assign(n, infinity);
        phi.assign(n, cap);
        type.assign(n, CellType::air);
        fill_generation = table.generation;
      }
    for (const unsigned int k : region)
      if (d[k] >= r)
        u[k] = std::isfinite(d[k]) ? r - d[k] : -infinity;
    // The depth is wanted where the surface terms read it (the curvature's
    // stencil, the ghost fluid's theta: two cells), not through the whole
    // body: beyond depth_limit the sweeps stop (on a graded grid in
    // Morton order they took 26 sweeps to the bottom of a dam break).
    const double u_max = r + depth_limit * 2 * r;
    // To the fixed point: the depth is then the same for any order of the
    // cells, so on any partition of them (a fixed count of sweeps left the
    // deep cells' depth to the partition's shape).
    for (const unsigned int k : owned_region)
      if (d[k] < r)
        candidate[k] = 1;
    n_depth_updates +=
      solve_to_fixed_point(table, u, [&](const unsigned int k) {
        const double v = upwind(k, u);
        return v <= u_max ? v : infinity;
      });

    // 3. phi = psi + r; cells the band did not reach lie at least
    //    depth_limit deep (phi = r - u_max), and the air is capped at
    //    air_limit, the value outside the region (uncapped, with three
    //    layers and 2 edges outside, the third layer reached 4-5 edges: a
    //    rim that the contours between the two values drew). The
    //    ghost cells too (d and u are their owners'), so that every rank
    //    sees its ghosts as their owners do.
    const auto set_phi = [&](const unsigned int k) {
      if (d[k] >= r)
        phi[k] = std::min(d[k], cap); // d = inf -> cap
      else
        phi[k] = std::isfinite(u[k]) ? r - u[k] : r - u_max;
      type[k] = phi[k] < 0 ? CellType::fluid : CellType::air;
    };
    for (const unsigned int k : region)
      set_phi(k);
    for (const unsigned int k : table.ghost_cells)
      set_phi(k);
  }

  template class LevelSet<1>;
  template class LevelSet<2>;
  template class LevelSet<3>;
} // namespace impm
