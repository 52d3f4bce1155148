#include <impm/methods/impm/hourglass_damping.h>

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
    const CellTable<dim>                       &table,
    const std::vector<unsigned int>            &cells,
    LinearAlgebra::distributed::Vector<double> &velocity) const
  {
    if (alpha == 0 || n_modes == 0)
      return;
    // Both vectors are zero between calls: the entries this call adds to
    // are reset where they are used.
    // The same partitioner object, not a compatible one: compatibility is
    // this rank's view only, and after a repartition that left this rank's
    // dofs as they were, the kept vectors' ghost exchange still followed
    // the old partition of the others (a hang at 16 ranks, doc/
    // adaptivity_and_parallel.md). A new partitioner is made on all ranks.
    if (correction.get_partitioner() != velocity.get_partitioner())
      {
        correction.reinit(velocity);
        count.reinit(velocity);
      }
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (const unsigned int cell : cells)
      {
        grid.dof_cell(table.cells[cell])->get_dof_indices(dofs);
        for (unsigned int c = 0; c < dim; ++c)
          {
            std::array<double, n_vertices> delta{};
            for (unsigned int k = 0; k < n_modes; ++k)
              {
                double projection = 0; // Gamma_k^T v
                for (unsigned int v = 0; v < n_vertices; ++v)
                  projection +=
                    modes[k][v] * velocity(dofs[grid.local_dof[v][c]]);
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
    // Each owned entry once (its count is reset when it is applied): those
    // of the cells, and those other ranks' cells added to.
    const auto apply_at = [&](const unsigned int k) {
      if (count.local_element(k) > 0)
        {
          velocity.local_element(k) -=
            correction.local_element(k) / count.local_element(k);
          correction.local_element(k) = 0;
          count.local_element(k)      = 0;
        }
    };
    const auto &partitioner = *velocity.get_partitioner();
    for (const unsigned int cell : cells)
      {
        grid.dof_cell(table.cells[cell])->get_dof_indices(dofs);
        for (const auto i : dofs)
          if (partitioner.in_local_range(i))
            apply_at(partitioner.global_to_local(i));
      }
    for (const auto &[begin, end] : partitioner.import_indices())
      for (unsigned int k = begin; k < end; ++k)
        apply_at(k);
    velocity.update_ghost_values();
  }

  template class HourglassDamping<1>;
  template class HourglassDamping<2>;
  template class HourglassDamping<3>;
} // namespace impm
