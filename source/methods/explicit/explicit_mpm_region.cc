// ExplicitMPM: construction and the active region (the cells with points
// and their nodal entries, doc/performance.md): bookkeeping without
// floating-point arithmetic, so it may live apart from the transfers.
#include <deal.II/base/mpi.h>

#include <deal.II/lac/vector.h>

#include <impm/core/exceptions.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/particles/particle_properties.h>
#include <impm/core/phase_timer.h>
#include <impm/particles/shape_functions.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace impm
{
  template <int dim>
  ExplicitMPM<dim>::ExplicitMPM(const BackgroundGrid<dim> &grid,
                                CellTable<dim>            &cells,
                                MaterialPoints<dim>       &points,
                                const Bodies<dim>         &bodies,
                                const Tensor<1, dim>      &body_force)
      : grid(grid)
      , cells(cells)
      , points(points)
      , bodies(bodies)
      , body_force(body_force)
  {
    for (unsigned int k = 0; k < bodies.size(); ++k)
      body_models.push_back(
        {dynamic_cast<const LinearElastic<dim> *>(&bodies[k]),
         dynamic_cast<const Hyperelastic<dim> *>(&bodies[k]),
         dynamic_cast<const NewtonianFluid<dim> *>(&bodies[k]),
         bodies[k].reference_density()});
  }

  template <int dim>
  void
  ExplicitMPM<dim>::reinit_nodal_fields()
  {
    mass.reinit(grid.locally_owned_dofs,
                grid.locally_relevant_dofs,
                grid.communicator);
    momentum.reinit(mass);
    force.reinit(mass);
    viscous_diagonal.reinit(mass);
    velocity_old.reinit(mass);
    velocity_new.reinit(mass);
    velocity_stress.reinit(mass);
    displacement.reinit(mass);
    moving_mesh_started = false;

    // Every owned and ghost cell's nodal entries, as indices into the
    // vectors' local storage (owned, then ghost), so the particle loops
    // neither look up global indices nor go through the constraints where a
    // cell has no hanging node (iMPM's RK3 stages reach into ghost cells).
    cells.update(grid);
    const auto                          &partitioner = *mass.get_partitioner();
    const unsigned int                   n_dofs = grid.fe.n_dofs_per_cell();
    std::vector<types::global_dof_index> dof_indices(n_dofs);
    std::array<unsigned int, n_vertices * dim> none;
    none.fill(numbers::invalid_unsigned_int);
    cell_dofs.assign(cells.n_cells(), none);
    cell_constrained.assign(cells.n_cells(), 0);
    for (const auto *list : {&cells.owned_cells, &cells.ghost_cells})
      for (const unsigned int j : *list)
        {
          grid.dof_cell(cells.cells[j])->get_dof_indices(dof_indices);
          for (unsigned int v = 0; v < n_vertices; ++v)
            for (unsigned int c = 0; c < dim; ++c)
              {
                const auto i              = dof_indices[grid.local_dof[v][c]];
                cell_dofs[j][v * dim + c] = partitioner.global_to_local(i);
                // update_grid() reads an owned dof's component as its local
                // index modulo dim.
                Assert(!partitioner.in_local_range(i) ||
                         cell_dofs[j][v * dim + c] % dim == c,
                       ExcInternalError());
                if (grid.hanging_node_constraints.is_constrained(i))
                  cell_constrained[j] = 1;
              }
        }
    if (contact != nullptr)
      {
        mass_gradient.reinit(mass);
        // int N_I over a Cartesian cell: its volume / 2^dim at each vertex.
        node_volume.reinit(mass);
        dealii::Vector<double> local(n_dofs);
        for (const unsigned int j : cells.owned_cells)
          {
            double volume = 1;
            for (unsigned int d = 0; d < dim; ++d)
              volume *= cells.extents[j][d];
            local = volume / n_vertices;
            grid.dof_cell(cells.cells[j])->get_dof_indices(dof_indices);
            grid.hanging_node_constraints.distribute_local_to_global(
              local, dof_indices, node_volume);
          }
        node_volume.compress(VectorOperation::add);
      }
    // The vectors are zero everywhere: no region yet.
    nodal_fields = {&mass,
                    &momentum,
                    &force,
                    &viscous_diagonal,
                    &velocity_old,
                    &velocity_new,
                    &velocity_stress};
    if (contact != nullptr)
      nodal_fields.push_back(&mass_gradient);
    // Sized once: nodal_fields keeps their addresses.
    body_fields.resize(contact != nullptr ? bodies.size() : 0);
    for (BodyFields &body : body_fields)
      for (Vector *field : {&body.mass,
                            &body.momentum,
                            &body.force,
                            &body.velocity_old,
                            &body.velocity_new,
                            &body.velocity_stress,
                            &body.mass_gradient})
        {
          field->reinit(mass);
          nodal_fields.push_back(field);
        }
    occupied.clear();
    active.clear();
    n_active_owned = 0;
    dof_marks.assign(mass.locally_owned_size() +
                       mass.get_partitioner()->n_ghost_indices(),
                     0);
    mark_value = 1; // no entry marked
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_active_region(
    const std::vector<unsigned int> &node_cells)
  {
    for (Vector *field : nodal_fields)
      for (const unsigned int i : active)
        field->local_element(i) = 0;
    active.clear();
    ++mark_value;
    occupied = points.occupied_cells();
    add_active_dofs(node_cells.empty() ? occupied : node_cells);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::extend_active_region()
  {
    occupied = points.occupied_cells();
    add_active_dofs(occupied);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::add_active_dofs(const std::vector<unsigned int> &node_cells)
  {
    const unsigned int n_local = dof_marks.size();
    if (gimp != nullptr) // every entry
      {
        active.resize(n_local);
        for (unsigned int i = 0; i < n_local; ++i)
          active[i] = i;
        n_active_owned = mass.locally_owned_size();
        return;
      }
    const auto &partitioner = *mass.get_partitioner();
    const auto  add         = [&](const unsigned int i) {
      if (dof_marks[i] != mark_value)
        {
          dof_marks[i] = mark_value;
          active.push_back(i);
        }
    };
    // Owned entries that other ranks hold as ghosts: their points' P2G
    // arrives there through compress().
    for (const auto &[begin, end] : partitioner.import_indices())
      for (unsigned int i = begin; i < end; ++i)
        add(i);
    for (const unsigned int c : node_cells)
      {
        if (!cells.owned[c])
          continue;
        for (const unsigned int i : cell_dofs[c])
          add(i);
        if (!cell_constrained[c])
          continue;
        // P2G condenses a hanging node's share onto its masters.
        for (const unsigned int i : cell_dofs[c])
          if (const auto *entries =
                grid.hanging_node_constraints.get_constraint_entries(
                  partitioner.local_to_global(i)))
            for (const auto &entry : *entries)
              if (partitioner.in_local_range(entry.first) ||
                  partitioner.is_ghost_entry(entry.first))
                add(partitioner.global_to_local(entry.first));
      }
    // The owned entries first; the order within does not matter (every
    // loop over them is entry by entry), and a sort would cost more than
    // the rest of this function at 10^6 points.
    const unsigned int n_owned = mass.locally_owned_size();
    n_active_owned             = std::partition(active.begin(),
                                    active.end(),
                                    [n_owned](const unsigned int i) {
                                      return i < n_owned;
                                    }) -
                     active.begin();
  }

  template <int dim>
  void
  ExplicitMPM<dim>::add_nodal_field(Vector &field)
  {
    field.reinit(mass);
    if (std::find(nodal_fields.begin(), nodal_fields.end(), &field) ==
        nodal_fields.end())
      nodal_fields.push_back(&field);
  }

  // The class is instantiated in explicit_mpm.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                                  \
  template ExplicitMPM<dim>::ExplicitMPM(const BackgroundGrid<dim> &,          \
                                         CellTable<dim> &,                     \
                                         MaterialPoints<dim> &,                \
                                         const Bodies<dim> &,                  \
                                         const Tensor<1, dim> &);              \
  template void ExplicitMPM<dim>::reinit_nodal_fields();                       \
  template void ExplicitMPM<dim>::add_nodal_field(Vector &);                   \
  template void ExplicitMPM<dim>::update_active_region(                        \
    const std::vector<unsigned int> &);                                        \
  template void ExplicitMPM<dim>::extend_active_region();                      \
  template void ExplicitMPM<dim>::add_active_dofs(                             \
    const std::vector<unsigned int> &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
