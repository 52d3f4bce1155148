#pragma once

#include <deal.II/base/point.h>

#include <array>

namespace impm
{
  using namespace dealii;

  /**
   * Q1 (linear/bilinear/trilinear) shape values and gradients on a Cartesian
   * cell, computed from the reference location in [0,1]^dim (seed 1 eq. 6;
   * seed 2 eq. 3). Vertex v is deal.II's: bit d of v says whether the vertex
   * sits at the upper end of direction d. This replaces FEValues in the hot
   * loops (doc/performance.md).
   */
  template <int dim>
  struct Q1Shape
  {
    static constexpr unsigned int n = 1u << dim;

    std::array<double, n> value;
    /// gradient[d][v]: direction-major, so that loops over the vertices
    /// run over contiguous values (and vectorize).
    std::array<std::array<double, n>, dim> gradient;

    /// @p inverse_h: 1 / cell extent per direction.
    inline void
    evaluate(const Point<dim> &xi, const std::array<double, dim> &inverse_h)
    {
      std::array<std::array<double, 2>, dim>
        w; // 1D factors at the lower/upper vertex
      for (unsigned int d = 0; d < dim; ++d)
        {
          w[d][0] = 1. - xi[d];
          w[d][1] = xi[d];
        }
      for (unsigned int v = 0; v < n; ++v)
        {
          double product = 1;
          for (unsigned int d = 0; d < dim; ++d)
            product *= w[d][(v >> d) & 1];
          value[v] = product;
          for (unsigned int d = 0; d < dim; ++d)
            {
              double g = ((v >> d) & 1) ? inverse_h[d] : -inverse_h[d];
              for (unsigned int e = 0; e < dim; ++e)
                if (e != d)
                  g *= w[e][(v >> e) & 1];
              gradient[d][v] = g;
            }
        }
    }
  };
} // namespace impm
