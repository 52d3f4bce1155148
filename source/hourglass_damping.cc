#include <impm/hourglass_damping.h>

namespace impm
{
  template <int dim>
  HourglassDamping<dim>::HourglassDamping()
  {
    // Subsets S of the directions with |S| >= 2, as bit masks.
    unsigned int k = 0;
    for (unsigned int S = 0; S < n_vertices; ++S)
      {
        if (__builtin_popcount(S) < 2)
          continue;
        for (unsigned int v = 0; v < n_vertices; ++v)
          {
            double g = 1;
            for (unsigned int d = 0; d < dim; ++d)
              if ((S >> d) & 1)
                g *= ((v >> d) & 1) ? 1. : -1.;
            modes[k][v] = g;
          }
        ++k;
      }
  }

  template <int dim>
  void
  HourglassDamping<dim>::apply(
    const BackgroundGrid<dim>                  &grid,
    const MaterialPoints<dim>                  &points,
    LinearAlgebra::distributed::Vector<double> &velocity) const
  {
    if (alpha == 0 || n_modes == 0)
      return;
    if (correction.size() != velocity.size() ||
        !correction.partitioners_are_compatible(*velocity.get_partitioner()))
      {
        correction.reinit(velocity);
        count.reinit(velocity);
      }
    correction = 0;
    count      = 0;
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        cell->get_dof_indices(dofs);
        for (unsigned int c = 0; c < dim; ++c)
          {
            std::array<double, n_vertices> delta{};
            for (unsigned int k = 0; k < n_modes; ++k)
              {
                double projection = 0; // Gamma_k^T v
                for (unsigned int v = 0; v < n_vertices; ++v)
                  projection += modes[k][v] * velocity(dofs[grid.local_dof[v][c]]);
                for (unsigned int v = 0; v < n_vertices; ++v)
                  delta[v] += alpha * projection * modes[k][v];
              }
            for (unsigned int v = 0; v < n_vertices; ++v)
              {
                const auto i = dofs[grid.local_dof[v][c]];
                correction(i) += delta[v];
                count(i) += 1;
              }
          }
      }
    correction.compress(VectorOperation::add);
    count.compress(VectorOperation::add);
    velocity.zero_out_ghost_values();
    for (unsigned int k = 0; k < velocity.locally_owned_size(); ++k)
      if (count.local_element(k) > 0)
        velocity.local_element(k) -=
          correction.local_element(k) / count.local_element(k);
    velocity.update_ghost_values();
  }

  template class HourglassDamping<1>;
  template class HourglassDamping<2>;
  template class HourglassDamping<3>;
} // namespace impm
