#include <deal.II/base/mpi.h>

#include <deal.II/lac/vector.h>

#include <impm/exceptions.h>
#include <impm/explicit_mpm.h>
#include <impm/particle_properties.h>
#include <impm/shape_functions.h>

#include <cmath>
#include <sstream>

namespace impm
{
  namespace
  {
    template <int dim>
    std::array<double, dim>
    inverse_extents(
      const typename Triangulation<dim>::active_cell_iterator &cell)
    {
      // Cartesian cell: vertex 0 is the lower, the last vertex the upper
      // corner.
      const Tensor<1, dim> extent =
        cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1) -
        cell->vertex(0);
      std::array<double, dim> inverse;
      for (unsigned int d = 0; d < dim; ++d)
        inverse[d] = 1. / extent[d];
      return inverse;
    }
  } // namespace

  StressUpdateScheme
  parse_stress_update_scheme(const std::string &name)
  {
    if (name == "USF")
      return StressUpdateScheme::USF;
    if (name == "USL")
      return StressUpdateScheme::USL;
    if (name == "MUSL")
      return StressUpdateScheme::MUSL;
    throw InputError("Time stepping/Scheme = " + name +
                     " is not one of USF, USL, MUSL.");
  }

  template <int dim>
  ExplicitMPM<dim>::ExplicitMPM(const BackgroundGrid<dim> &grid,
                                MaterialPoints<dim>       &points,
                                const LinearElastic<dim>  &material,
                                const Tensor<1, dim>      &gravity)
      : grid(grid)
      , points(points)
      , material(material)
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
    velocity_old.reinit(mass);
    velocity_new.reinit(mass);
    velocity_stress.reinit(mass);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::particle_to_grid(const bool forces)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    const unsigned int     n_dofs     = grid.fe.n_dofs_per_cell();

    mass     = 0;
    momentum = 0;
    force    = 0;

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    dealii::Vector<double> local_mass(n_dofs), local_momentum(n_dofs),
      local_force(n_dofs);
    Q1Shape<dim> shape;

    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        const auto inverse_h = inverse_extents<dim>(cell);

        std::array<double, n_vertices>                  m{};
        std::array<std::array<double, dim>, n_vertices> p{}, f{};
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const ArrayView<const double> props = particle.get_properties();
            shape.evaluate(particle.get_reference_location(), inverse_h);
            const double                  m_p = props[Props::mass];
            const double                  V_p = props[Props::volume];
            const SymmetricTensor<2, dim> sigma =
              read_symmetric_tensor<dim>(&props[Props::stress]);
            for (unsigned int v = 0; v < n_vertices; ++v)
              {
                const double mN = m_p * shape.value[v];
                m[v] += mN;
                for (unsigned int c = 0; c < dim; ++c)
                  {
                    p[v][c] += mN * props[Props::velocity + c];
                    if (!forces)
                      continue;
                    double div = 0; // (sigma . grad N)_c
                    for (unsigned int d = 0; d < dim; ++d)
                      div += sigma[c][d] * shape.gradient[v][d];
                    f[v][c] += mN * gravity[c] - V_p * div; // eq. 8 and eq. 7
                  }
              }
          }
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int c = 0; c < dim; ++c)
            {
              const unsigned int i = grid.local_dof[v][c];
              local_mass[i]        = m[v];
              local_momentum[i]    = p[v][c];
              local_force[i]       = f[v][c];
            }
        cell->get_dof_indices(dof_indices);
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
      }
    mass.compress(VectorOperation::add);
    momentum.compress(VectorOperation::add);
    force.compress(VectorOperation::add);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_grid(const double dt, const double time)
  {
    unsigned int n_bad = 0;
    for (unsigned int k = 0; k < mass.locally_owned_size(); ++k)
      {
        const double m = mass.local_element(k);
        if (m > 0) // nodes without mass are skipped, not divided by
          {
            const double v_old            = momentum.local_element(k) / m;
            velocity_old.local_element(k) = v_old;
            velocity_new.local_element(k) =
              v_old + dt * force.local_element(k) / m;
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
    grid.hanging_node_constraints.distribute(velocity_old);
    grid.velocity_constraints.distribute(velocity_new);
    velocity_old.update_ghost_values();
    velocity_new.update_ghost_values();
  }

  template <int dim>
  void
  ExplicitMPM<dim>::grid_to_particles(const double dt)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    const unsigned int     n_dofs     = grid.fe.n_dofs_per_cell();

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    Q1Shape<dim>                         shape;

    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        const auto inverse_h = inverse_extents<dim>(cell);
        cell->get_dof_indices(dof_indices);
        std::array<std::array<double, dim>, n_vertices> v_new, dv;
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int c = 0; c < dim; ++c)
            {
              const auto i = dof_indices[grid.local_dof[v][c]];
              v_new[v][c]  = velocity_new(i);
              dv[v][c]     = v_new[v][c] - velocity_old(i);
            }

        for (auto &particle : points.handler.particles_in_cell(cell))
          {
            ArrayView<double> props = particle.get_properties();
            shape.evaluate(particle.get_reference_location(), inverse_h);
            Tensor<1, dim> increment, grid_velocity;
            for (unsigned int v = 0; v < n_vertices; ++v)
              for (unsigned int c = 0; c < dim; ++c)
                {
                  increment[c] += shape.value[v] * dv[v][c];
                  grid_velocity[c] += shape.value[v] * v_new[v][c];
                }
            // FLIP velocity and position in the new grid velocity (seed 1
            // eq. 16-17; seed 2 eq. 9).
            for (unsigned int c = 0; c < dim; ++c)
              props[Props::velocity + c] += increment[c];
            particle.set_location(particle.get_location() + dt * grid_velocity);
          }
      }
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_stress(const Vector &grid_velocity, const double dt)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    const unsigned int     n_dofs     = grid.fe.n_dofs_per_cell();

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    Q1Shape<dim>                         shape;
    unsigned int                         n_inverted     = 0;
    types::particle_index                first_inverted = 0;

    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        const auto inverse_h = inverse_extents<dim>(cell);
        cell->get_dof_indices(dof_indices);
        std::array<std::array<double, dim>, n_vertices> v_grid;
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int c = 0; c < dim; ++c)
            v_grid[v][c] = grid_velocity(dof_indices[grid.local_dof[v][c]]);

        for (auto &particle : points.handler.particles_in_cell(cell))
          {
            ArrayView<double> props = particle.get_properties();
            // The reference location is that of the step's start (the sort
            // comes last), so these are the shape functions N^n.
            shape.evaluate(particle.get_reference_location(), inverse_h);
            Tensor<2, dim> velocity_gradient;
            for (unsigned int v = 0; v < n_vertices; ++v)
              for (unsigned int c = 0; c < dim; ++c)
                for (unsigned int d = 0; d < dim; ++d)
                  velocity_gradient[c][d] +=
                    v_grid[v][c] * shape.gradient[v][d];

            // Rate form of the stress (eq. 27-28) and the volumetric strain.
            const SymmetricTensor<2, dim> strain_increment =
              dt * symmetrize(velocity_gradient);
            write_symmetric_tensor(
              read_symmetric_tensor<dim>(&props[Props::stress]) +
                material.stress_increment(strain_increment),
              &props[Props::stress]);
            write_symmetric_tensor(read_symmetric_tensor<dim>(
                                     &props[Props::strain]) +
                                     strain_increment,
                                   &props[Props::strain]);
            props[Props::volume] *= 1. + trace(strain_increment);
            if (!(props[Props::volume] > 0) ||
                !std::isfinite(props[Props::volume]))
              if (n_inverted++ == 0)
                first_inverted = particle.get_id();
          }
      }
    if (Utilities::MPI::sum(n_inverted, grid.communicator) > 0)
      {
        const auto ids =
          Utilities::MPI::all_gather(grid.communicator,
                                     std::make_pair(n_inverted,
                                                    first_inverted));
        std::ostringstream message;
        message
          << "the volume of "
          << Utilities::MPI::sum(n_inverted, grid.communicator)
          << " material point(s) is no longer positive and finite (first: id ";
        for (const auto &[n, id] : ids)
          if (n > 0)
            {
              message << id;
              break;
            }
        message << ") after a step of dt = " << dt
                << ": the step is unstable; lower the CFL number or use Scheme "
                   "= MUSL.";
        throw RunFailure(message.str());
      }
  }

  template <int dim>
  void
  ExplicitMPM<dim>::grid_velocity_from_momentum()
  {
    for (unsigned int k = 0; k < mass.locally_owned_size(); ++k)
      {
        const double m = mass.local_element(k);
        velocity_stress.local_element(k) =
          m > 0 ? momentum.local_element(k) / m : 0.;
      }
    velocity_stress.zero_out_ghost_values();
    grid.velocity_constraints.distribute(velocity_stress);
    velocity_stress.update_ghost_values();
  }

  template <int dim>
  void
  ExplicitMPM<dim>::step(const StressUpdateScheme scheme,
                         const double             dt,
                         const double             time)
  {
    // Delta t^n of eq. 10 for the velocities; Delta t^{n-1/2} for USF's
    // stress, which takes the particles from t^{n-1} to t^n.
    const double dt_velocity = previous_dt > 0 ? 0.5 * (previous_dt + dt) : dt;
    const double dt_previous = previous_dt > 0 ? previous_dt : dt;
    switch (scheme)
      {
        case StressUpdateScheme::USF:
          particle_to_grid(/*forces=*/false);
          grid_velocity_from_momentum();
          update_stress(velocity_stress, dt_previous);
          particle_to_grid(/*forces=*/true);
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          break;
        case StressUpdateScheme::USL:
          particle_to_grid();
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          update_stress(velocity_new, dt);
          break;
        case StressUpdateScheme::MUSL:
          particle_to_grid();
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          // Remap the updated particle momentum with the same N^n (eq. 48).
          particle_to_grid(/*forces=*/false);
          grid_velocity_from_momentum();
          update_stress(velocity_stress, dt);
          break;
      }
    previous_dt = dt;
    points.sort_into_cells(grid, time + dt);
  }

  template class ExplicitMPM<1>;
  template class ExplicitMPM<2>;
  template class ExplicitMPM<3>;
} // namespace impm
