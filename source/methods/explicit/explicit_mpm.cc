#include <deal.II/base/mpi.h>

#include <deal.II/lac/vector.h>

#include <impm/core/exceptions.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/particles/particle_properties.h>
#include <impm/core/phase_timer.h>
#include <impm/methods/explicit/deformed_cell.h>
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
                                const MaterialModel<dim>  &model,
                                const Tensor<1, dim>      &gravity)
      : grid(grid)
      , cells(cells)
      , points(points)
      , model(model)
      , elastic(dynamic_cast<const LinearElastic<dim> *>(&model))
      , fluid(dynamic_cast<const NewtonianFluid<dim> *>(&model))
      , reference_density(model.reference_density())
      , gravity(gravity)
  {}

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

    // Every locally owned cell's nodal entries, as indices into the vectors'
    // local storage (owned, then ghost), so the particle loops neither look
    // up global indices nor go through the constraints where a cell has no
    // hanging node.
    cells.update(grid.get_triangulation());
    const auto                          &partitioner = *mass.get_partitioner();
    const unsigned int                   n_dofs = grid.fe.n_dofs_per_cell();
    std::vector<types::global_dof_index> dof_indices(n_dofs);
    cell_dofs.assign(cells.n_cells(), {});
    cell_constrained.assign(cells.n_cells(), 0);
    for (const unsigned int j : cells.owned_cells)
      {
        grid.dof_cell(cells.cells[j])->get_dof_indices(dof_indices);
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int c = 0; c < dim; ++c)
            {
              const auto i              = dof_indices[grid.local_dof[v][c]];
              cell_dofs[j][v * dim + c] = partitioner.global_to_local(i);
              if (grid.hanging_node_constraints.is_constrained(i))
                cell_constrained[j] = 1;
            }
      }
    // The vectors are zero everywhere: no region yet.
    nodal_fields = {&mass,
                    &momentum,
                    &force,
                    &viscous_diagonal,
                    &velocity_old,
                    &velocity_new,
                    &velocity_stress};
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
  ExplicitMPM<dim>::particle_to_grid(const bool forces,
                                     const bool collect_time_step_sums)
  {
    PhaseTimer phase(timer, "P2G");
    const bool collect = collect_time_step_sums && time_step_sums != nullptr;
    using Props        = ParticleProperties<dim>;
    const unsigned int n_dofs = grid.fe.n_dofs_per_cell();

    viscous_floor =
      forces && internal_force == InternalForce::deviatoric && viscosity > 0;
    // Zero outside the region already; a ghost entry may hold an owner's
    // value (update_ghost_values), which compress would add again.
    for (Vector *field : {&mass, &momentum, &force, &viscous_diagonal})
      {
        if (field == &viscous_diagonal && !viscous_floor)
          continue;
        for (const unsigned int i : active)
          field->local_element(i) = 0;
        field->zero_out_ghost_values();
      }
    const bool stress_force = forces && internal_force != InternalForce::none;

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    dealii::Vector<double> local_mass(n_dofs), local_momentum(n_dofs),
      local_force(n_dofs), local_diagonal(n_dofs);
    Q1Shape<dim> shape;

    for (const unsigned int c : occupied)
      {
        const auto &cell      = cells.cells[c];
        const auto &ld        = cell_dofs[c];
        const auto  inverse_h = inverse_extents(c);
        std::array<std::array<double, n_vertices>, dim> u_cell{};
        if (moving_mesh_started)
          u_cell = cell_values(displacement, ld);

        std::array<double, n_vertices>                  m{}, c_visc{};
        std::array<std::array<double, n_vertices>, dim> p{}, f{};
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const double    *props     = particle.get_properties().data();
            const Point<dim> reference = particle.get_reference_location();
            shape.evaluate(reference, inverse_h);
            if (moving_mesh_started)
              internal::map_gradients_to_deformed_cell<dim, n_vertices>(shape.gradient,
                                                              u_cell);
            const double m_p = props[Props::mass];
            const double V_p = props[Props::volume];
            if (collect) // the critical time step's sums, in the same pass
              time_step_sums->add_point(c,
                                        m_p,
                                        V_p,
                                        reference,
                                        &props[Props::stress]);
            // sigma (its deviator for iMPM) as a plain matrix: the internal
            // force is -V_p sigma grad N (eq. 7 of seed 2, eq. 14 of seed 1).
            double sigma[dim][dim] = {};
            if (stress_force)
              {
                SymmetricTensor<2, dim> s =
                  read_symmetric_tensor<dim>(&props[Props::stress]);
                if (internal_force == InternalForce::deviatoric)
                  s = deviator(s);
                for (unsigned int a = 0; a < dim; ++a)
                  for (unsigned int b = 0; b < dim; ++b)
                    sigma[a][b] = s[a][b];
              }
            if (gimp != nullptr)
              {
                // GIMP: straight into the nodal vectors (no hanging nodes).
                evaluate_gimp(c, particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int a = 0; a < dim; ++a)
                    {
                      const auto   i  = gimp_weights.dofs[k][a];
                      const double mN = m_p * gimp_weights.value[k];
                      mass(i) += mN;
                      momentum(i) += mN * props[Props::velocity + a];
                      if (!forces)
                        continue;
                      double div = 0;
                      for (unsigned int b = 0; b < dim; ++b)
                        div += sigma[a][b] * gimp_weights.gradient[k][b];
                      force(i) += mN * gravity[a] - V_p * div; // eq. 14-15
                      if (viscous_floor)
                        {
                          double g2 = 0;
                          for (unsigned int b = 0; b < dim; ++b)
                            g2 += gimp_weights.gradient[k][b] *
                                  gimp_weights.gradient[k][b];
                          viscous_diagonal(i) += 2 * viscosity * V_p * g2;
                        }
                    }
                continue;
              }
            // The vertex loops are innermost: contiguous, they vectorize.
            std::array<double, n_vertices> mN;
            for (unsigned int v = 0; v < n_vertices; ++v)
              {
                mN[v] = m_p * shape.value[v];
                m[v] += mN[v];
              }
            for (unsigned int a = 0; a < dim; ++a)
              for (unsigned int v = 0; v < n_vertices; ++v)
                p[a][v] += mN[v] * props[Props::velocity + a];
            if (forces) // eq. 8 and eq. 7: m N g - V sigma grad N
              for (unsigned int a = 0; a < dim; ++a)
                {
                  std::array<double, dim> V_sigma;
                  for (unsigned int b = 0; b < dim; ++b)
                    V_sigma[b] = V_p * sigma[a][b];
                  for (unsigned int v = 0; v < n_vertices; ++v)
                    {
                      double div = 0;
                      for (unsigned int b = 0; b < dim; ++b)
                        div += V_sigma[b] * shape.gradient[b][v];
                      f[a][v] += mN[v] * gravity[a] - div;
                    }
                }
            if (viscous_floor)
              for (unsigned int v = 0; v < n_vertices; ++v)
                {
                  double g2 = 0;
                  for (unsigned int b = 0; b < dim; ++b)
                    g2 += shape.gradient[b][v] * shape.gradient[b][v];
                  c_visc[v] += 2 * viscosity * V_p * g2;
                }
          }
        if (gimp != nullptr)
          continue;
        if (!cell_constrained[c])
          {
            for (unsigned int v = 0; v < n_vertices; ++v)
              for (unsigned int a = 0; a < dim; ++a)
                {
                  const unsigned int i = ld[v * dim + a];
                  mass.local_element(i) += m[v];
                  momentum.local_element(i) += p[a][v];
                  force.local_element(i) += f[a][v];
                  if (viscous_floor)
                    viscous_diagonal.local_element(i) += c_visc[v];
                }
            continue;
          }
        // Hanging nodes: condensed onto their masters.
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int a = 0; a < dim; ++a)
            {
              const unsigned int i = grid.local_dof[v][a];
              local_mass[i]        = m[v];
              local_momentum[i]    = p[a][v];
              local_force[i]       = f[a][v];
              local_diagonal[i]    = c_visc[v];
            }
        grid.dof_cell(cells.cells[c])->get_dof_indices(dof_indices);
        grid.hanging_node_constraints.distribute_local_to_global(local_mass,
                                                                 dof_indices,
                                                                 mass);
        grid.hanging_node_constraints.distribute_local_to_global(local_momentum,
                                                                 dof_indices,
                                                                 momentum);
        if (forces)
          grid.hanging_node_constraints.distribute_local_to_global(local_force,
                                                                   dof_indices,
                                                                   force);
        if (viscous_floor)
          grid.hanging_node_constraints.distribute_local_to_global(
            local_diagonal,
            dof_indices,
            viscous_diagonal);
      }
    mass.compress(VectorOperation::add);
    momentum.compress(VectorOperation::add);
    force.compress(VectorOperation::add);
    if (viscous_floor)
      viscous_diagonal.compress(VectorOperation::add);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_grid(const double dt, const double time)
  {
    PhaseTimer   phase(timer, "grid update");
    unsigned int n_bad = 0;
    // Outside the region every entry is zero, velocities included.
    for (unsigned int a = 0; a < n_active_owned; ++a)
      {
        const unsigned int k = active[a];
        const double       m = mass.local_element(k);
        if (m > 0) // nodes without mass are skipped, not divided by
          {
            const double v_old            = momentum.local_element(k) / m;
            velocity_old.local_element(k) = v_old;
            // A node with little mass cannot take an explicit viscous force:
            // its mass is floored at 4 dt C_ii (C the viscous damping
            // matrix). Explicit stability needs dt (row sum of |C|) / m <= 2,
            // and a row sum reaches about 8 C_ii in 3D when the points lie
            // near the node's far side.
            const double m_update =
              viscous_floor
                ? std::max(m, 4 * dt * viscous_diagonal.local_element(k))
                : m;
            velocity_new.local_element(k) =
              v_old + dt * force.local_element(k) / m_update;
            if (!std::isfinite(velocity_new.local_element(k)))
              ++n_bad;
          }
        else
          {
            velocity_old.local_element(k) = 0;
            velocity_new.local_element(k) = 0;
          }
      }
    n_bad = Utilities::MPI::sum(n_bad, grid.communicator);
    if (n_bad > 0)
      {
        std::ostringstream message;
        message
          << n_bad
          << " nodal velocity values are not finite in the grid update at time "
          << time << " (dt = " << dt
          << "); the time step is probably above the critical one.";
        throw RunFailure(message.str());
      }
    velocity_old.zero_out_ghost_values();
    velocity_new.zero_out_ghost_values();
    grid.local_hanging_node_constraints.distribute(velocity_old);
    grid.local_velocity_constraints.distribute(velocity_new);
    velocity_old.update_ghost_values();
    velocity_new.update_ghost_values();
  }

  template class ExplicitMPM<1>;
  template class ExplicitMPM<2>;
  template class ExplicitMPM<3>;
} // namespace impm
