#pragma once

// The one grid-to-point loop of ExplicitMPM, included by the translation
// units whose particle passes use it (the explicit step's and iMPM's G2P):
// each instantiates it with its own point update inlined.

#include <impm/methods/explicit/deformed_cell.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/particles/shape_functions.h>

namespace impm
{
  template <int dim>
  template <unsigned int what, typename PointUpdate>
  void
  ExplicitMPM<dim>::for_each_point(const Vector &velocity,
                                   const Vector *previous_velocity,
                                   PointUpdate &&update) const
  {
    // A pass of each_body() skips the other bodies' points; the loop without
    // that test is an instance of its own (measured: G2P 8 % slower with
    // the test in the one loop).
    if (body_filter == numbers::invalid_unsigned_int)
      for_each_point_of<what, false>(velocity, previous_velocity, update);
    else
      for_each_point_of<what, true>(velocity, previous_velocity, update);
  }

  template <int dim>
  template <unsigned int what, bool one_body, typename PointUpdate>
  void
  ExplicitMPM<dim>::for_each_point_of(const Vector &velocity,
                                      const Vector *previous_velocity,
                                      PointUpdate  &update) const
  {
    constexpr bool with_increment = what & GridValues::increment;
    constexpr bool with_gradient  = what & GridValues::gradient;
    Assert(!with_increment || previous_velocity != nullptr,
           ExcInternalError());
    constexpr bool mapped = what & GridValues::moved_cell;
    // A loop invariant as a local: the point update writes through
    // pointers the compiler cannot tell from the members.
    const bool         use_gimp = gimp != nullptr;
    const unsigned int only     = body_filter; // each_body()
    Assert(mapped == moving_mesh_started, ExcInternalError());
    Q1Shape<dim> shape;
    for (const unsigned int c : occupied)
      {
        const auto &ld        = cell_dofs[c];
        const auto  inverse_h = inverse_extents(c);
        std::array<std::array<double, n_vertices>, dim> u_cell;
        if (mapped)
          u_cell = cell_values(displacement, ld);
        const auto v_cell = cell_values(velocity, ld);
        std::array<std::array<double, n_vertices>, dim> dv;
        if (with_increment)
          {
            dv = cell_values(*previous_velocity, ld);
            for (unsigned int a = 0; a < dim; ++a)
              for (unsigned int v = 0; v < n_vertices; ++v)
                dv[a][v] = v_cell[a][v] - dv[a][v];
          }

        const auto range = points.handler.particles_in_cell(cells.cells[c]);
        for (auto it = range.begin(); it != range.end(); ++it)
          {
            if (one_body &&
                Bodies<dim>::body_of(it->get_properties().data()) != only)
              continue;
            // Three objects, not one struct of 15 doubles, whose zeroing
            // compiled to a `rep stos` in the profile; the G2P pass was
            // not measured faster for it (the moved_cell flag was what
            // restored its speed, doc/architecture.md).
            Tensor<1, dim> velocity_p, increment_p;
            Tensor<2, dim> gradient_p;
            if (use_gimp)
              {
                // uGIMP (seed 1 eq. 8, 10): the weights reach the nodes of
                // the neighbours; no hanging nodes.
                const auto &w = evaluate_gimp(c, *it);
                for (unsigned int k = 0; k < w.n; ++k)
                  for (unsigned int a = 0; a < dim; ++a)
                    {
                      const auto   i = w.dofs[k][a];
                      const double v = velocity(i);
                      if (what & GridValues::value)
                        velocity_p[a] += w.value[k] * v;
                      if (with_increment)
                        increment_p[a] +=
                          w.value[k] * (v - (*previous_velocity)(i));
                      if (with_gradient)
                        for (unsigned int b = 0; b < dim; ++b)
                          gradient_p[a][b] += v * w.gradient[k][b];
                    }
              }
            else
              {
                // The reference location is that of the step's start (the
                // sort comes last): these are the shape functions N^n.
                shape.evaluate(it->get_reference_location(), inverse_h);
                if (mapped)
                  internal::map_gradients_to_deformed_cell<dim, n_vertices>(
                    shape.gradient, u_cell);
                // The vertex loops are innermost: contiguous, they
                // vectorize.
                for (unsigned int a = 0; a < dim; ++a)
                  for (unsigned int v = 0; v < n_vertices; ++v)
                    {
                      if (with_increment)
                        increment_p[a] += shape.value[v] * dv[a][v];
                      if (what & GridValues::value)
                        velocity_p[a] += shape.value[v] * v_cell[a][v];
                    }
                if (with_gradient)
                  for (unsigned int a = 0; a < dim; ++a)
                    for (unsigned int b = 0; b < dim; ++b)
                      for (unsigned int v = 0; v < n_vertices; ++v)
                        gradient_p[a][b] +=
                          v_cell[a][v] * shape.gradient[b][v];
              }
            update(c, it, PointGridValues<dim>{velocity_p, increment_p, gradient_p});
          }
      }
  }
} // namespace impm
