// IncompressibleMPM: the divergence at the cell centres (seed 1 eq. 29) and
// the nodal pressure gradient with the fluid weights (eq. 44-51).
#include <deal.II/base/geometry_info.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/timer.h>

#include <impm/core/exceptions.h>
#include <impm/methods/impm/incompressible_mpm.h>
#include <impm/particles/particle_properties.h>
#include <impm/core/phase_timer.h>
#include <impm/particles/shape_functions.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

namespace impm
{
  template <int dim>
  void
  IncompressibleMPM<dim>::divergence_at_centres(const Vector        &v,
                                                std::vector<double> &div)
  {
    constexpr unsigned int n_vertices = 1u << dim;
    const double           half_power = 1. / (1u << (dim - 1));
    // Set on the owned region only (0 in its air cells), the one place it
    // is read: a fill of the whole vector made the step's cost grow with
    // the box (doc/performance.md).
    const auto &cell_dofs = mpm.local_cell_dofs();
    div.resize(table.n_cells());
    for (const unsigned int c : level_set.owned_region)
      {
        div[c] = 0;
        if (level_set.type[c] != CellType::fluid)
          continue;
        // The cell's walls (bit 2 d + upper): on each, the normal component
        // of v* is zero at the face's vertices, for this cell; a vertex at
        // an obstacle's convex corner keeps its v* for the cells beside the
        // wall's plane (doc/incompressible_mpm.md, "Walls in the
        // projection").
        // An inflow face's normal component is the Inflow velocity (the
        // flux that enters), its tangential ones v*, as on the walls.
        unsigned int walls = 0, inflow = 0;
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          if (f->neighbor < 0 && !pressure_problem.air_behind(f->boundary_id))
            (pressure_problem.boundary_types[f->boundary_id] ==
                 BoundaryType::inflow ?
               inflow :
               walls) |= 1u << (2 * f->direction + f->upper);
        double sum = 0; // eq. 29 at the centre: dN/dx_d = +-(1/2)^(dim-1)/h_d
        for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            {
              const unsigned int bit = 1u << (2 * d + ((vertex >> d) & 1));
              if ((walls & bit) != 0)
                continue;
              const unsigned int dof = cell_dofs[c][vertex * dim + d];
              sum += (((vertex >> d) & 1) ? 1. : -1.) / table.extents[c][d] *
                     ((inflow & bit) != 0 ?
                        grid.inflow_velocity(
                          v.get_partitioner()->local_to_global(dof)) :
                        v.local_element(dof));
            }
        div[c] = half_power * sum;
      }
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::nodal_pressure_gradient(Vector &grad)
  {
    // The projection's pressure (eq. 28), not the reported one
    // (doc/incompressible_mpm.md, "The pressure of the increment").
    const auto &p        = pressure_problem.pressure;
    const auto &phi      = level_set.phi;
    const auto &type     = level_set.type;
    const auto  ghost_of = [&](const unsigned int fluid_cell,
                              const int          air_cell) {
      return pressure_problem.ghost_pressure(fluid_cell, air_cell, phi);
    };
    const auto &cell_dofs = mpm.local_cell_dofs();
    zero_in_region(grad);
    zero_in_region(weight);
    for (const unsigned int c : level_set.owned_region)
      for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
        {
          // Each face once: from its lower cell, from the finer side of a
          // hanging face, and at the boundary.
          if (f->relation == 2 || (f->relation == 0 && !f->upper))
            continue;
          const bool fluid_c = type[c] == CellType::fluid;
          double     g       = 0; // d p / d x_direction on the face
          if (f->neighbor < 0)
            {
              if (!fluid_c)
                continue;
              if (pressure_problem.air_behind(f->boundary_id))
                {
                  const double p_ghost = ghost_of(c, -1);
                  g =
                    (f->upper ? p_ghost - p[c] : p[c] - p_ghost) / f->distance;
                }
              // A solid wall: grad p . n = 0 on it (section 4.3).
            }
          else
            {
              const unsigned int n       = f->neighbor;
              const bool         fluid_n = type[n] == CellType::fluid;
              if (!fluid_c && !fluid_n) // beta = 0 (eq. 49)
                continue;
              double p_c = fluid_c ? p[c] : ghost_of(n, c);
              double p_n = fluid_n ? p[n] : ghost_of(c, n);
              if (pressure_problem.hanging_face_is_fluid(table, *f, c))
                {
                  // The fine side of a hanging face: the mean of the fine
                  // cells against the coarse one, as in the Poisson flux.
                  p_c = 0;
                  for (unsigned int k = f->group_begin; k < f->group_end; ++k)
                    p_c += p[table.group_cells[k]];
                  p_c /= f->group_end - f->group_begin;
                }
              g = (f->upper ? p_n - p_c : p_c - p_n) / f->distance;
            }
          const unsigned int face = 2 * f->direction + f->upper;
          for (unsigned int i = 0; i < GeometryInfo<dim>::vertices_per_face;
               ++i)
            {
              const unsigned int dof =
                cell_dofs[c][GeometryInfo<dim>::face_to_cell_vertices(face, i) *
                               dim +
                             f->direction];
              grad.local_element(dof) += g;
              weight.local_element(dof) += 1;
            }
        }
    grad.compress(VectorOperation::add);
    weight.compress(VectorOperation::add);
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      {
        const unsigned int k = mpm.active_dofs()[a];
        if (weight.local_element(k) > 0) // w = beta / sum beta (eq. 47-51)
          grad.local_element(k) /= weight.local_element(k);
      }
    grad.update_ghost_values();
  }

  // The class is instantiated in incompressible_mpm.cc; these are its
  // members defined here.
#define IMPM_INSTANTIATE(dim) \
  template void IncompressibleMPM<dim>::divergence_at_centres(const Vector &, std::vector<double> &); \
  template void IncompressibleMPM<dim>::nodal_pressure_gradient(Vector &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
