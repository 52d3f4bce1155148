#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/grid/obstacle.h>

#include <algorithm>

namespace impm
{
  namespace
  {
    /// Whether @p test holds for any multi-index from @p from to @p to
    /// (inclusive, the first coordinate fastest); stops at the first.
    template <int dim, typename Test>
    bool
    any_index(const std::array<unsigned int, dim> &from,
              const std::array<unsigned int, dim> &to,
              const Test                          &test)
    {
      std::array<unsigned int, dim> i = from;
      while (true)
        {
          if (test(i))
            return true;
          unsigned int d = 0;
          while (d < dim && ++i[d] > to[d])
            i[d] = from[d], ++d;
          if (d == dim)
            return false;
        }
    }
  } // namespace

  template <int dim>
  void
  Obstacle<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Obstacle");
    {
      Functions::ParsedFunction<dim>::declare_parameters(prm, 1);
      prm.set("Function expression", "0");
      prm.declare_entry(
        "Boundary type",
        "no slip",
        Patterns::Selection("no slip|free slip"),
        "The walls' condition on the faces between solid and other cells: "
        "no slip (the velocity is zero on them) or free slip (its component "
        "normal to the face is zero). The obstacle is solid where the "
        "function of x, y[, z] is > 0.5 at the centre of a cell of edge "
        "Cell size, or of the finest cells near it with Adaptive "
        "refinement/Criterion = obstacle (doc/geometry.md); 0 is none.");
    }
    prm.leave_subsection();
  }

  template <int dim>
  void
  Obstacle<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Obstacle");
    expression    = parse_function(function, prm, "Grid/Obstacle");
    boundary_type = parse_boundary_type(prm.get("Boundary type"));
    prm.leave_subsection();
  }

  template <int dim>
  void
  Obstacle<dim>::build(const Point<dim>                    &lower_corner,
                       const double                         cell_size,
                       const std::array<unsigned int, dim> &n_cells,
                       const unsigned int                   fine_levels)
  {
    lower  = lower_corner;
    h      = cell_size;
    n      = n_cells;
    levels = fine_levels;
    solid.clear();
    blocks.clear();
    fine.clear();
    n_solid_cells = 0;
    checksum      = 0;
    if (Utilities::trim(expression) == "0")
      return;
    std::size_t size = 1;
    for (unsigned int d = 0; d < dim; ++d)
      size *= n[d];
    const auto multi_index = [&](std::size_t index) {
      std::array<unsigned int, dim> i;
      for (unsigned int d = 0; d < dim; ++d)
        {
          i[d] = index % n[d];
          index /= n[d];
        }
      return i;
    };
    const auto solid_at = [&](const Point<dim> &x) {
      const double value = function.value(x);
      require_finite_value("Grid/Obstacle", expression, x, value);
      return value > 0.5;
    };
    solid.assign(size, false);
    for (std::size_t index = 0; index < size; ++index)
      {
        const std::array<unsigned int, dim> i = multi_index(index);
        Point<dim>                          x;
        for (unsigned int d = 0; d < dim; ++d)
          x[d] = lower[d] + (i[d] + 0.5) * h;
        solid[index] = solid_at(x);
      }

    // The fine lattice in the lattice cells within one cell of a solid one:
    // such a cell becomes solid, fluid or mixed by its fine cells.
    if (levels > 0)
      {
        std::vector<bool> candidate(size, false);
        for (std::size_t index = 0; index < size; ++index)
          if (solid[index])
            {
              const std::array<unsigned int, dim> i = multi_index(index);
              std::array<unsigned int, dim>       from, to;
              for (unsigned int d = 0; d < dim; ++d)
                {
                  from[d] = i[d] > 0 ? i[d] - 1 : 0;
                  to[d]   = std::min(i[d] + 1, n[d] - 1);
                }
              any_index<dim>(from, to, [&](const auto &j) {
                std::size_t k = 0;
                for (int d = dim - 1; d >= 0; --d)
                  k = k * n[d] + j[d];
                candidate[k] = true;
                return false;
              });
            }
        const unsigned int m       = 1u << levels;
        const std::size_t  n_block = Utilities::pow(m, dim);
        std::vector<bool>  block(n_block);
        for (std::size_t index = 0; index < size; ++index)
          if (candidate[index])
            {
              const std::array<unsigned int, dim> i = multi_index(index);
              std::size_t                         n_fine_solid = 0;
              for (std::size_t b = 0; b < n_block; ++b)
                {
                  Point<dim>  x;
                  std::size_t rest = b;
                  for (unsigned int d = 0; d < dim; ++d, rest /= m)
                    x[d] = lower[d] + (i[d] + (rest % m + 0.5) / m) * h;
                  block[b] = solid_at(x);
                  n_fine_solid += block[b];
                }
              solid[index] = n_fine_solid > 0;
              if (n_fine_solid > 0 && n_fine_solid < n_block)
                {
                  blocks[index] = fine.size();
                  fine.insert(fine.end(), block.begin(), block.end());
                  // Exact in a double up to 2^53: the sum of the solid
                  // fine cells' indices in the whole fine lattice.
                  for (std::size_t b = 0; b < n_block; ++b)
                    if (block[b])
                      checksum += static_cast<double>(index * n_block + b + 1);
                }
            }
      }

    first.fill(~0u);
    last.fill(0);
    std::size_t n_whole = 0;
    for (std::size_t index = 0; index < size; ++index)
      if (solid[index])
        {
          ++n_solid_cells;
          n_whole += blocks.count(index) == 0;
          // Exact in a double up to 2^53: the sum of the indices.
          checksum += static_cast<double>(index);
          const std::array<unsigned int, dim> i = multi_index(index);
          for (unsigned int d = 0; d < dim; ++d)
            {
              first[d] = std::min(first[d], i[d]);
              last[d]  = std::max(last[d], i[d]);
            }
        }
    if (n_whole == size)
      throw InputError("Grid/Obstacle/Function expression = " + expression +
                       " is > 0.5 at the centre of every cell of the box: "
                       "the obstacle must leave room for the material.");
    if (n_solid_cells == 0)
      solid.clear();
  }

  template <int dim>
  bool
  Obstacle<dim>::solid_cell(const Point<dim>  &centre,
                            const unsigned int level) const
  {
    if (n_solid_cells == 0)
      return false;
    const std::size_t index = coarse_index(centre);
    if (!solid[index])
      return false;
    const auto block = blocks.find(index);
    if (block == blocks.end())
      return true;
    if (level >= levels)
      return fine[block->second + fine_index(centre)];
    // Every fine cell inside: the span of 2^(levels - level) fine cells per
    // direction around the centre.
    const unsigned int m    = 1u << levels;
    const unsigned int span = 1u << (levels - level);
    std::array<unsigned int, dim> from, to;
    for (unsigned int d = 0; d < dim; ++d)
      {
        const double t =
          (centre[d] - lower[d]) / h * m - lattice_index(centre[d], d) * m;
        from[d] = static_cast<unsigned int>(
          std::clamp<long>(std::lround(t - 0.5 * span), 0, m - span));
        to[d] = from[d] + span - 1;
      }
    return !any_index<dim>(from, to, [&](const auto &j) {
      std::size_t b = 0;
      for (int d = dim - 1; d >= 0; --d)
        b = b * m + j[d];
      return !fine[block->second + b];
    });
  }

  template <int dim>
  bool
  Obstacle<dim>::within(const Point<dim> &lower_corner,
                        const Point<dim> &upper_corner,
                        const double      distance) const
  {
    if (n_solid_cells == 0)
      return false;
    // The fine cells whose closed boxes meet the closed box grown by the
    // distance (to a millionth of a fine cell), clipped to the solid
    // cells' span.
    const unsigned int m         = 1u << levels;
    const double       fine_h    = h / m;
    const double       tolerance = distance + 1e-6 * fine_h;
    std::array<unsigned int, dim> from, to;
    for (unsigned int d = 0; d < dim; ++d)
      {
        const long lo = static_cast<long>(
          std::floor((lower_corner[d] - lower[d] - tolerance) / fine_h));
        const long hi = static_cast<long>(std::floor(
          (upper_corner[d] - lower[d] + tolerance) / fine_h));
        const long a = std::max<long>(lo, static_cast<long>(first[d]) * m);
        const long b =
          std::min<long>(hi, (static_cast<long>(last[d]) + 1) * m - 1);
        if (a > b)
          return false;
        from[d] = a, to[d] = b;
      }
    return any_index<dim>(from, to, [&](const auto &i) {
      Point<dim> x;
      for (unsigned int d = 0; d < dim; ++d)
        x[d] = lower[d] + (i[d] + 0.5) * fine_h;
      return contains(x);
    });
  }

  template <int dim>
  bool
  Obstacle<dim>::near(const Point<dim> &lower_corner,
                      const Point<dim> &upper_corner) const
  {
    if (n_solid_cells == 0)
      return false;
    // The lattice cells whose closed boxes meet the closed box, one more
    // on each side, clipped to the solid cells' span.
    std::array<unsigned int, dim> from, to;
    for (unsigned int d = 0; d < dim; ++d)
      {
        const double tolerance = 1e-6 * h;
        const long   lo =
          static_cast<long>(
            std::floor((lower_corner[d] - lower[d] - tolerance) / h)) -
          1;
        const long hi =
          static_cast<long>(
            std::floor((upper_corner[d] - lower[d] + tolerance) / h)) +
          1;
        const long a = std::max<long>(lo, first[d]);
        const long b = std::min<long>(hi, last[d]);
        if (a > b)
          return false;
        from[d] = a, to[d] = b;
      }
    return any_index<dim>(from, to, [&](const auto &i) {
      std::size_t index = 0;
      for (int d = dim - 1; d >= 0; --d)
        index = index * n[d] + i[d];
      return static_cast<bool>(solid[index]);
    });
  }

  template class Obstacle<1>;
  template class Obstacle<2>;
  template class Obstacle<3>;
} // namespace impm
