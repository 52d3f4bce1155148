#pragma once

#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

#include <array>

namespace impm
{
  namespace internal
  {
    // Moving mesh (seed 2 section 2.2): the cell map moved by the nodal
    // displacements u_v, F = I + sum_v u_v (x) dN_v/dX; the gradients in the
    // current configuration are F^-T dN_v/dX.
    template <int dim, std::size_t n_vertices>
    inline void
    map_gradients_to_deformed_cell(
      std::array<std::array<double, n_vertices>, dim>       &gradient,
      const std::array<std::array<double, n_vertices>, dim> &u)
    {
      using namespace dealii;
      Tensor<2, dim> F = unit_symmetric_tensor<dim>();
      for (unsigned int v = 0; v < n_vertices; ++v)
        for (unsigned int c = 0; c < dim; ++c)
          for (unsigned int d = 0; d < dim; ++d)
            F[c][d] += u[c][v] * gradient[d][v];
      const Tensor<2, dim> F_inverse_transpose = transpose(invert(F));
      for (unsigned int v = 0; v < n_vertices; ++v)
        {
          Tensor<1, dim> g;
          for (unsigned int d = 0; d < dim; ++d)
            g[d] = gradient[d][v];
          g = F_inverse_transpose * g;
          for (unsigned int d = 0; d < dim; ++d)
            gradient[d][v] = g[d];
        }
    }
  } // namespace internal
} // namespace impm
