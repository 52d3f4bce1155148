#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/point.h>

#include <impm/grid/boundary_type.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The solids inside the box (subsection Grid/Obstacle; doc/geometry.md):
   * a function of x, solid where it is > 0.5, evaluated once at the centres
   * of the box's cells of edge Cell size (the lattice) and, with @p levels
   * > 0 (Adaptive refinement/Criterion = obstacle), at the centres of the
   * fine lattice of edge Cell size / 2^levels inside the lattice cells
   * within one cell of a solid one. A (fine) lattice cell is solid or not
   * as a whole, so the obstacle is a staircase, fixed for the run: the
   * children of a solid cell are solid, those of a fluid cell fluid, and
   * refining never puts a point into a solid cell. A lattice cell that
   * holds solid and fluid fine cells is *mixed*: a grid cell as large as it
   * is neither, and the grid keeps the cells there at the finest level.
   * Several obstacles are one function.
   */
  template <int dim>
  class Obstacle
  {
  public:
    /// Declares subsection Obstacle (inside subsection Grid).
    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Obstacle (inside subsection Grid).
    void
    parse_parameters(ParameterHandler &prm);

    /// Evaluates the function on the lattice of @p n cells of edge @p h
    /// from @p lower, and on the fine lattice @p levels below it near the
    /// solid cells (InputError where it is not finite, or where every cell
    /// would be solid).
    void
    build(const Point<dim>                    &lower,
          const double                         h,
          const std::array<unsigned int, dim> &n,
          const unsigned int                   levels = 0);

    /// True when the function is solid somewhere.
    bool
    exists() const
    {
      return n_solid_cells > 0;
    }

    /// True where @p x (in the box) lies in a solid (fine) lattice cell.
    bool
    contains(const Point<dim> &x) const
    {
      if (n_solid_cells == 0)
        return false;
      const std::size_t index = coarse_index(x);
      if (!solid[index])
        return false;
      if (levels == 0)
        return true;
      const auto block = blocks.find(index);
      return block == blocks.end() || fine[block->second + fine_index(x)];
    }

    /// True when the cell of edge h / 2^@p level (@p level >= 0) around
    /// @p centre (in the box) is solid as a whole: a cell of a solid lattice
    /// cell, or of a mixed one whose fine cells inside it are all solid.
    bool
    solid_cell(const Point<dim> &centre, const unsigned int level) const;

    /// True when a solid (fine) lattice cell lies within @p distance of
    /// the closed box from @p lower_corner to @p upper_corner (in every
    /// coordinate; 0: it touches the box at a face, an edge or a vertex).
    bool
    within(const Point<dim> &lower_corner,
           const Point<dim> &upper_corner,
           const double      distance) const;

    /// True when a solid lattice cell lies within one lattice cell of the
    /// closed box from @p lower_corner to @p upper_corner (touching it, at
    /// a face, an edge or a vertex).
    bool
    near(const Point<dim> &lower_corner, const Point<dim> &upper_corner) const;

    /// The walls' condition on the obstacle's faces.
    BoundaryType boundary_type = BoundaryType::no_slip;
    /// The fine lattice's levels below the lattice (0: none).
    unsigned int levels = 0;
    /// Lattice cells with solid in them, and a checksum of which (and of
    /// the mixed cells' solid fine cells; for checkpoints).
    unsigned long long n_solid_cells = 0;
    double             checksum      = 0;

  private:
    std::size_t
    coarse_index(const Point<dim> &x) const
    {
      std::size_t index = 0;
      for (int d = dim - 1; d >= 0; --d)
        index = index * n[d] + lattice_index(x[d], d);
      return index;
    }

    /// The index of @p x's fine cell within its lattice cell's block.
    std::size_t
    fine_index(const Point<dim> &x) const
    {
      const unsigned int m     = 1u << levels;
      std::size_t        index = 0;
      for (int d = dim - 1; d >= 0; --d)
        {
          const double t = (x[d] - lower[d]) / h * m;
          const long   i = static_cast<long>(std::floor(t)) -
                         static_cast<long>(lattice_index(x[d], d)) * m;
          index = index * m + std::clamp<long>(i, 0, m - 1);
        }
      return index;
    }

    unsigned int
    lattice_index(const double x, const unsigned int d) const
    {
      const double i = std::floor((x - lower[d]) / h);
      return i < 0 ? 0 : (i >= n[d] ? n[d] - 1 : static_cast<unsigned int>(i));
    }

    Functions::ParsedFunction<dim> function;
    std::string                    expression;
    Point<dim>                     lower;
    double                         h = 1;
    std::array<unsigned int, dim>  n{};
    /// The lattice's cells with solid in them, x fastest.
    std::vector<bool> solid;
    /// The mixed lattice cells' fine cells: the offset of each one's block
    /// of 2^(dim levels) in @p fine (x fastest).
    std::unordered_map<std::size_t, std::size_t> blocks;
    std::vector<bool>                            fine;
    /// The solid cells' lattice indices span [first, last] per direction.
    std::array<unsigned int, dim> first{}, last{};
  };
} // namespace impm
