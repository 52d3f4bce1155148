#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/boundary_type.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The box faces of type `inflow` (doc/geometry.md, "Inflow"): the
   * velocity the fluid enters with (subsection Grid/Boundary/Inflow
   * velocity, a function of x and t), which is the velocity condition of
   * the faces' nodes, and the material that enters. Each inflow face
   * carries a lattice of injection sites at the regular seeding's spacing
   * s = Cell size / Particles per cell; a site accumulates the depth
   * u.n dt that entered through it, and each time that depth reaches s a
   * point is injected at the centre of the slab that entered (depth s/2
   * plus the excess). The sites are the same on every rank, so that the
   * injected points, their ids and the run do not depend on the partition.
   */
  template <int dim>
  class Inflow
  {
  public:
    Inflow();

    /// Declares subsection Inflow velocity (inside Grid/Boundary).
    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Inflow velocity (inside Grid/Boundary).
    void
    parse_parameters(ParameterHandler &prm);

    /// The injection sites of the faces of type inflow among
    /// @p boundary_types (the box's 2 dim faces first), at @p spacing on
    /// the box from @p lower to @p upper.
    void
    build_sites(const std::array<BoundaryType, 2 * dim + 1> &boundary_types,
                const Point<dim>                            &lower,
                const Point<dim>                            &upper,
                const double                                 spacing);

    /// True when a face of the box is of type inflow.
    bool
    exists() const
    {
      return !faces.empty();
    }

    /// The inflow velocity at @p x and time @p t (InputError where the
    /// function is not finite).
    Tensor<1, dim>
    velocity(const Point<dim> &x, const double t) const;

    /// The inflow faces, in the order of deal.II's face numbers.
    unsigned int
    n_faces() const
    {
      return faces.size();
    }
    /// deal.II's face number of inflow face @p i.
    unsigned int
    face_number(const unsigned int i) const
    {
      return faces[i].face;
    }
    /// The number of sites of inflow face @p i.
    std::size_t
    n_sites(const unsigned int i) const
    {
      return faces[i].depth.size();
    }

    /// Calls @p f(site) for each site of inflow face @p i whose centre lies
    /// in the half-open box [@p lo, @p hi) of a cell's face, so that each
    /// site belongs to one cell of the face.
    template <typename F>
    void
    for_each_site_in(const unsigned int i,
                     const Point<dim>  &lo,
                     const Point<dim>  &hi,
                     const F           &f) const;

    /// A point to inject: where, through which inflow face (0 ..
    /// n_faces()) and site.
    struct NewPoint
    {
      Point<dim>   location;
      unsigned int face;
      std::size_t  site;
    };

    /**
     * Advances every site by the depth u(x_site, @p time).n @p dt that
     * entered through it in a step (nothing where the flow leaves or
     * stands) and returns the points to inject, in the order of the faces
     * and sites (the same on every rank). @p skip(x) leaves out a site
     * whose first slab lies in a solid cell (its depth is not kept).
     */
    template <typename Skip>
    std::vector<NewPoint>
    advance(const double time, const double dt, const Skip &skip);

    /// The sites' depths, by name (doc/checkpoint.md); load() throws
    /// InputError for another set of sites.
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    double spacing = 0;

  private:
    /// The sites of one face: a lattice of (dim - 1) directions.
    struct Face
    {
      unsigned int                    face;      // deal.II's face number
      std::array<unsigned int, dim>   n_sites{}; // 1 in the normal direction
      std::vector<double>             depth;
    };
    std::vector<Face>                 faces;
    Point<dim>                        lower, upper;
    mutable Functions::ParsedFunction<dim> function;
    std::string                       expression;
  };


  template <int dim>
  template <typename Skip>
  std::vector<typename Inflow<dim>::NewPoint>
  Inflow<dim>::advance(const double time, const double dt, const Skip &skip)
  {
    std::vector<NewPoint> points;
    for (unsigned int i = 0; i < faces.size(); ++i)
      {
        Face              &face   = faces[i];
        const unsigned int normal = face.face / 2;
        const double       sign   = face.face % 2 ? -1. : 1.; // inward
        const double wall = face.face % 2 ? upper[normal] : lower[normal];
        for (std::size_t k = 0; k < face.depth.size(); ++k)
          {
            Point<dim>  x;
            std::size_t rest = k;
            for (unsigned int d = 0; d < dim; ++d)
              if (d == normal)
                x[d] = wall;
              else
                {
                  x[d] = lower[d] + (rest % face.n_sites[d] + 0.5) * spacing;
                  rest /= face.n_sites[d];
                }
            const double u_n = sign * velocity(x, time)[normal];
            double      &depth = face.depth[k];
            if (!(u_n > 0))
              {
                depth = 0; // the wall of a face at rest or flowing out
                continue;
              }
            Point<dim> first = x;
            first[normal] += sign * 0.5 * spacing;
            if (skip(first))
              {
                depth = 0;
                continue;
              }
            depth += u_n * dt;
            // One point per slab of depth s that entered, at the slab's
            // centre (where the regular seeding puts a cell's points). A
            // slab in to round-off counts: the depth is a sum of u dt, and
            // whether the slab that ends on the face at End time entered
            // must not depend on the step sizes' last bits.
            while (depth >= spacing * (1 - 1e-9))
              {
                depth = std::max(0., depth - spacing);
                Point<dim> at = x;
                at[normal] += sign * (depth + 0.5 * spacing);
                points.push_back({at, i, k});
              }
          }
      }
    return points;
  }

  template <int dim>
  template <typename F>
  void
  Inflow<dim>::for_each_site_in(const unsigned int i,
                                const Point<dim>  &lo,
                                const Point<dim>  &hi,
                                const F           &f) const
  {
    // Site j's centre lower + (j + 1/2) s lies in [lo, hi) for j from
    // ceil((lo - lower) / s - 1/2) to below that of hi; the neighbour
    // cell's bound is the same number, so a site on a cell boundary
    // belongs to one of the two.
    const Face                   &face = faces[i];
    std::array<unsigned int, dim> first{}, last{};
    for (unsigned int d = 0; d < dim; ++d)
      {
        if (d == face.face / 2)
          {
            last[d] = 1;
            continue;
          }
        const auto bound = [&](const double x) {
          const double j = std::ceil((x - lower[d]) / spacing - 0.5 - 1e-9);
          return static_cast<unsigned int>(
            std::clamp(j, 0., double(face.n_sites[d])));
        };
        first[d] = bound(lo[d]);
        last[d]  = bound(hi[d]);
        if (first[d] >= last[d])
          return;
      }
    std::array<unsigned int, dim> j = first;
    while (true)
      {
        std::size_t site = 0;
        for (int d = dim - 1; d >= 0; --d)
          site = site * face.n_sites[d] + (d == int(face.face / 2) ? 0 : j[d]);
        f(site);
        unsigned int d = 0;
        for (; d < dim; ++d)
          {
            if (d == face.face / 2)
              continue;
            if (++j[d] < last[d])
              break;
            j[d] = first[d];
          }
        if (d == dim)
          return;
      }
  }
} // namespace impm
