// MaterialPoints: what a checkpoint and the failure snapshot keep of the
// points (doc/checkpoint.md).
#include <impm/core/exceptions.h>
#include <impm/particles/material_points.h>

namespace impm
{
  template <int dim>
  void
  MaterialPoints<dim>::save(SavedState &state) const
  {
    state.set("n_properties", double(n_properties_per_point()));
    state.set("n_removed", double(n_removed_total));
    state.set("n_injected", double(n_injected_total));
    state.set("moved_since_compaction", double(moved_since_compaction));
  }

  template <int dim>
  void
  MaterialPoints<dim>::load(const SavedState &state)
  {
    if (!state.has("n_properties") ||
        state.get_vector("n_properties") !=
          std::vector<double>{double(n_properties_per_point())})
      throw InputError("the checkpoint " + state.source() +
                       " stores another set of particle properties (written "
                       "by another version of impm, or for another "
                       "Material/Model).");
    n_removed_total        = state.get_count("n_removed");
    // Checkpoints from before the inflow faces have none.
    n_injected_total =
      state.has("n_injected") ? state.get_count("n_injected") : 0;
    moved_since_compaction = state.get_count("moved_since_compaction");
  }

  template <int dim>
  void
  MaterialPoints<dim>::backup(const BackgroundGrid<dim> &grid)
  {
    backup_cells.clear();
    backup_ids.clear();
    backup_data.clear();
    backup_data.reserve(handler.n_locally_owned_particles() *
                        (2 * dim + n_properties_per_point()));
    const auto &tria = grid.get_triangulation();
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned() && handler.n_particles_in_cell(cell) > 0)
        for (const auto &particle : handler.particles_in_cell(cell))
          {
            backup_cells.push_back(cell->active_cell_index());
            backup_ids.push_back(particle.get_id());
            const Point<dim> x = particle.get_location();
            const Point<dim> r = particle.get_reference_location();
            for (unsigned int d = 0; d < dim; ++d)
              backup_data.push_back(x[d]);
            for (unsigned int d = 0; d < dim; ++d)
              backup_data.push_back(r[d]);
            const auto props = particle.get_properties();
            backup_data.insert(backup_data.end(), props.begin(), props.end());
          }
    have_backup = true;
  }

  template <int dim>
  bool
  MaterialPoints<dim>::restore(const BackgroundGrid<dim> &grid)
  {
    if (!have_backup)
      return false;
    const auto &tria = grid.get_triangulation();
    std::vector<typename Triangulation<dim>::active_cell_iterator> by_index(
      tria.n_active_cells());
    for (const auto &cell : tria.active_cell_iterators())
      by_index[cell->active_cell_index()] = cell;
    handler.clear_particles();
    const double      *data    = backup_data.data();
    const unsigned int n_props = n_properties_per_point();
    for (unsigned int i = 0; i < backup_ids.size(); ++i)
      {
        Point<dim> x, r;
        for (unsigned int d = 0; d < dim; ++d)
          x[d] = *data++;
        for (unsigned int d = 0; d < dim; ++d)
          r[d] = *data++;
        handler.insert_particle(x,
                                r,
                                backup_ids[i],
                                by_index[backup_cells[i]],
                                ArrayView<const double>(data, n_props));
        data += n_props;
      }
    handler.update_cached_numbers();
    return true;
  }

  // The class is instantiated in material_points.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                            \
  template void MaterialPoints<dim>::save(SavedState &) const;           \
  template void MaterialPoints<dim>::load(const SavedState &);           \
  template void MaterialPoints<dim>::backup(const BackgroundGrid<dim> &);                           \
  template bool MaterialPoints<dim>::restore(const BackgroundGrid<dim> &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
