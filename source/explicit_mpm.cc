#include <deal.II/base/mpi.h>

#include <deal.II/lac/vector.h>

#include <impm/exceptions.h>
#include <impm/explicit_mpm.h>
#include <impm/phase_timer.h>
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

    // Moving mesh (seed 2 section 2.2): the cell map moved by the nodal
    // displacements u_v, F = I + sum_v u_v (x) dN_v/dX; the gradients in the
    // current configuration are F^-T dN_v/dX.
    template <int dim, std::size_t n_vertices>
    void
    map_gradients_to_deformed_cell(
      std::array<std::array<double, dim>, n_vertices>       &gradient,
      const std::array<std::array<double, dim>, n_vertices> &u)
    {
      Tensor<2, dim> F = unit_symmetric_tensor<dim>();
      for (unsigned int v = 0; v < n_vertices; ++v)
        for (unsigned int c = 0; c < dim; ++c)
          for (unsigned int d = 0; d < dim; ++d)
            F[c][d] += u[v][c] * gradient[v][d];
      const Tensor<2, dim> F_inverse_transpose = transpose(invert(F));
      for (unsigned int v = 0; v < n_vertices; ++v)
        {
          Tensor<1, dim> g;
          for (unsigned int d = 0; d < dim; ++d)
            g[d] = gradient[v][d];
          g = F_inverse_transpose * g;
          for (unsigned int d = 0; d < dim; ++d)
            gradient[v][d] = g[d];
        }
    }

    // The cell's nodal values of a ghosted nodal vector field.
    template <int dim, std::size_t n_vertices>
    std::array<std::array<double, dim>, n_vertices>
    cell_values(
      const LinearAlgebra::distributed::Vector<double>            &field,
      const std::vector<types::global_dof_index>                  &dofs,
      const std::array<std::array<unsigned int, dim>, n_vertices> &local_dof)
    {
      std::array<std::array<double, dim>, n_vertices> values;
      for (unsigned int v = 0; v < n_vertices; ++v)
        for (unsigned int c = 0; c < dim; ++c)
          values[v][c] = field(dofs[local_dof[v][c]]);
      return values;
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
    if (name == "moving mesh")
      return StressUpdateScheme::moving_mesh;
    throw InputError("Time stepping/Scheme = " + name +
                     " is not one of USF, USL, MUSL, moving mesh.");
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
    viscous_diagonal.reinit(mass);
    velocity_old.reinit(mass);
    velocity_new.reinit(mass);
    velocity_stress.reinit(mass);
    displacement.reinit(mass);
    moving_mesh_started = false;
  }

  template <int dim>
  void
  ExplicitMPM<dim>::particle_to_grid(const bool forces,
                                     const bool collect_time_step_sums)
  {
    PhaseTimer phase(timer, "P2G");
    const bool collect = collect_time_step_sums && time_step_sums != nullptr;
    using Props        = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    const unsigned int     n_dofs     = grid.fe.n_dofs_per_cell();

    mass     = 0;
    momentum = 0;
    force    = 0;
    viscous_floor =
      forces && internal_force == InternalForce::deviatoric && viscosity > 0;
    if (viscous_floor)
      viscous_diagonal = 0;

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    dealii::Vector<double> local_mass(n_dofs), local_momentum(n_dofs),
      local_force(n_dofs), local_diagonal(n_dofs);
    Q1Shape<dim> shape;

    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        const auto inverse_h = inverse_extents<dim>(cell);
        cell->get_dof_indices(dof_indices);
        std::array<std::array<double, dim>, n_vertices> u_cell{};
        if (moving_mesh_started)
          u_cell = cell_values<dim, n_vertices>(displacement,
                                                dof_indices,
                                                grid.local_dof);

        std::array<double, n_vertices>                  m{}, c_visc{};
        std::array<std::array<double, dim>, n_vertices> p{}, f{};
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const ArrayView<const double> props = particle.get_properties();
            const Point<dim> reference = particle.get_reference_location();
            shape.evaluate(reference, inverse_h);
            if (moving_mesh_started)
              map_gradients_to_deformed_cell<dim, n_vertices>(shape.gradient,
                                                              u_cell);
            const double m_p = props[Props::mass];
            const double V_p = props[Props::volume];
            if (collect) // the critical time step's sums, in the same pass
              time_step_sums->add_point(cell->active_cell_index(),
                                        m_p,
                                        V_p,
                                        reference,
                                        &props[Props::stress]);
            SymmetricTensor<2, dim> sigma;
            if (internal_force != InternalForce::none)
              sigma = read_symmetric_tensor<dim>(&props[Props::stress]);
            if (internal_force == InternalForce::deviatoric)
              sigma = deviator(sigma);
            if (gimp != nullptr)
              {
                // GIMP: straight into the nodal vectors (no hanging nodes).
                evaluate_gimp(cell->active_cell_index(), particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int c = 0; c < dim; ++c)
                    {
                      const auto   i  = gimp_weights.dofs[k][c];
                      const double mN = m_p * gimp_weights.value[k];
                      mass(i) += mN;
                      momentum(i) += mN * props[Props::velocity + c];
                      if (!forces)
                        continue;
                      double div = 0;
                      if (internal_force != InternalForce::none)
                        for (unsigned int d = 0; d < dim; ++d)
                          div += sigma[c][d] * gimp_weights.gradient[k][d];
                      force(i) += mN * gravity[c] - V_p * div; // eq. 14-15
                      if (viscous_floor)
                        {
                          double g2 = 0;
                          for (unsigned int d = 0; d < dim; ++d)
                            g2 += gimp_weights.gradient[k][d] *
                                  gimp_weights.gradient[k][d];
                          viscous_diagonal(i) += 2 * viscosity * V_p * g2;
                        }
                    }
                continue;
              }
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
                    if (internal_force != InternalForce::none)
                      for (unsigned int d = 0; d < dim; ++d)
                        div += sigma[c][d] * shape.gradient[v][d];
                    f[v][c] += mN * gravity[c] - V_p * div; // eq. 8 and eq. 7
                  }
                if (viscous_floor)
                  {
                    double g2 = 0;
                    for (unsigned int d = 0; d < dim; ++d)
                      g2 += shape.gradient[v][d] * shape.gradient[v][d];
                    c_visc[v] += 2 * viscosity * V_p * g2;
                  }
              }
          }
        if (gimp != nullptr)
          continue;
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int c = 0; c < dim; ++c)
            {
              const unsigned int i = grid.local_dof[v][c];
              local_mass[i]        = m[v];
              local_momentum[i]    = p[v][c];
              local_force[i]       = f[v][c];
              local_diagonal[i]    = c_visc[v];
            }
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
            local_diagonal, dof_indices, viscous_diagonal);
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
    PhaseTimer phase(timer, "grid update");
    unsigned int n_bad = 0;
    for (unsigned int k = 0; k < mass.locally_owned_size(); ++k)
      {
        const double m = mass.local_element(k);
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
              viscous_floor ?
                std::max(m, 4 * dt * viscous_diagonal.local_element(k)) :
                m;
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
    grid.hanging_node_constraints.distribute(velocity_old);
    grid.velocity_constraints.distribute(velocity_new);
    velocity_old.update_ghost_values();
    velocity_new.update_ghost_values();
  }

  template <int dim>
  void
  ExplicitMPM<dim>::grid_to_particles(const double dt)
  {
    PhaseTimer phase(timer, "G2P");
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
            Tensor<1, dim>    increment, grid_velocity;
            if (gimp != nullptr)
              {
                evaluate_gimp(cell->active_cell_index(), particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int c = 0; c < dim; ++c)
                    {
                      const auto i = gimp_weights.dofs[k][c];
                      grid_velocity[c] +=
                        gimp_weights.value[k] * velocity_new(i);
                      increment[c] += gimp_weights.value[k] *
                                      (velocity_new(i) - velocity_old(i));
                    }
              }
            else
              {
                shape.evaluate(particle.get_reference_location(), inverse_h);
                for (unsigned int v = 0; v < n_vertices; ++v)
                  for (unsigned int c = 0; c < dim; ++c)
                    {
                      increment[c] += shape.value[v] * dv[v][c];
                      grid_velocity[c] += shape.value[v] * v_new[v][c];
                    }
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
    PhaseTimer phase(timer, "stress update");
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
        std::array<std::array<double, dim>, n_vertices> u_cell{};
        if (moving_mesh_started)
          u_cell = cell_values<dim, n_vertices>(displacement,
                                                dof_indices,
                                                grid.local_dof);
        const auto v_grid = cell_values<dim, n_vertices>(grid_velocity,
                                                         dof_indices,
                                                         grid.local_dof);

        for (auto &particle : points.handler.particles_in_cell(cell))
          {
            ArrayView<double> props = particle.get_properties();
            // The reference location is that of the step's start (the sort
            // comes last), so these are the shape functions N^n.
            shape.evaluate(particle.get_reference_location(), inverse_h);
            if (moving_mesh_started)
              map_gradients_to_deformed_cell<dim, n_vertices>(shape.gradient,
                                                              u_cell);
            Tensor<2, dim> velocity_gradient;
            if (gimp != nullptr)
              {
                evaluate_gimp(cell->active_cell_index(), particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int c = 0; c < dim; ++c)
                    for (unsigned int d = 0; d < dim; ++d)
                      velocity_gradient[c][d] +=
                        grid_velocity(gimp_weights.dofs[k][c]) *
                        gimp_weights.gradient[k][d];
              }
            else
              for (unsigned int v = 0; v < n_vertices; ++v)
                for (unsigned int c = 0; c < dim; ++c)
                  for (unsigned int d = 0; d < dim; ++d)
                    velocity_gradient[c][d] +=
                      v_grid[v][c] * shape.gradient[v][d];

            // Rate form of the stress (eq. 27-28) and the volumetric strain.
            const SymmetricTensor<2, dim> strain_increment =
              dt * symmetrize(velocity_gradient);
            if (fluid == nullptr)
              write_symmetric_tensor(
                read_symmetric_tensor<dim>(&props[Props::stress]) +
                  material.stress_increment(strain_increment),
                &props[Props::stress]);
            write_symmetric_tensor(read_symmetric_tensor<dim>(
                                     &props[Props::strain]) +
                                     strain_increment,
                                   &props[Props::strain]);
            props[Props::volume] *= 1. + trace(strain_increment);
            if (fluid != nullptr)
              {
                // WCMPM: the pressure of the equation of state at the
                // particle density (seed 1 eq. 19-20), the viscous stress
                // from the strain rate (eq. 24).
                SymmetricTensor<2, dim> sigma;
                if (fluid->viscosity > 0)
                  sigma = fluid->deviatoric_stress(strain_increment / dt);
                const double p =
                  fluid->pressure(props[Props::mass] / props[Props::volume]);
                for (unsigned int d = 0; d < dim; ++d)
                  sigma[d][d] -= p;
                write_symmetric_tensor(sigma, &props[Props::stress]);
              }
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
    PhaseTimer phase(timer, "grid update");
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
  double
  ExplicitMPM<dim>::step(const StressUpdateScheme       scheme,
                         const std::function<double()> &choose_time_step,
                         const double                   time)
  {
    if (time_step_sums != nullptr)
      time_step_sums->begin_sums(grid.get_triangulation(),
                                 material,
                                 time_step_sums->formula);
    // After the first P2G, which collects the formula's sums: dt, Delta t^n
    // of eq. 10 for the velocities, and Delta t^{n-1/2} for USF's stress,
    // which takes the particles from t^{n-1} to t^n.
    double     dt = 0, dt_velocity = 0, dt_previous = 0;
    const auto choose = [&]() {
      dt          = choose_time_step();
      dt_velocity = previous_dt > 0 ? 0.5 * (previous_dt + dt) : dt;
      dt_previous = previous_dt > 0 ? previous_dt : dt;
    };
    switch (scheme)
      {
        case StressUpdateScheme::moving_mesh:
          step_moving_mesh(choose, dt, dt_velocity, time);
          previous_dt = dt;
          return dt; // the points keep their cells: no sort
        case StressUpdateScheme::USF:
          particle_to_grid(/*forces=*/false, /*collect=*/true);
          choose();
          grid_velocity_from_momentum();
          update_stress(velocity_stress, dt_previous);
          particle_to_grid(/*forces=*/true);
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          break;
        case StressUpdateScheme::USL:
          particle_to_grid(/*forces=*/true, /*collect=*/true);
          choose();
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          update_stress(velocity_new, dt);
          break;
        case StressUpdateScheme::MUSL:
          particle_to_grid(/*forces=*/true, /*collect=*/true);
          choose();
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          // Remap the updated particle momentum with the same N^n (eq. 48).
          particle_to_grid(/*forces=*/false);
          grid_velocity_from_momentum();
          update_stress(velocity_stress, dt);
          break;
      }
    previous_dt = dt;
    PhaseTimer phase(timer, "sort");
    points.sort_into_cells(grid, time + dt);
    return dt;
  }

  template <int dim>
  void
  ExplicitMPM<dim>::step_moving_mesh(const std::function<void()> &choose,
                                     const double                &dt,
                                     const double                &dt_velocity,
                                     const double                 time)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    if (!moving_mesh_started)
      {
        // The nodal velocity v^{-1/2} from the particles, once; from then on
        // the grid carries its own velocity and displacement.
        particle_to_grid(/*forces=*/false);
        update_grid(0., time);
        mesh_velocity.reinit(velocity_new);
        mesh_velocity       = velocity_new;
        displacement        = 0;
        moving_mesh_started = true;
      }
    Vector &velocity = mesh_velocity; // v^{n-1/2}, becomes v^{n+1/2}
    // Mass and forces in the moved cells, and the formula's sums.
    particle_to_grid(/*forces=*/true, /*collect=*/true);
    choose();
    unsigned int n_bad = 0;
    for (unsigned int k = 0; k < mass.locally_owned_size(); ++k)
      {
        const double m = mass.local_element(k);
        velocity.local_element(k) =
          m > 0 ? velocity.local_element(k) +
                    dt_velocity * force.local_element(k) / m
                : 0.; // eq. 10
        if (!std::isfinite(velocity.local_element(k)))
          ++n_bad;
      }
    if (Utilities::MPI::sum(n_bad, grid.communicator) > 0)
      throw RunFailure("nodal velocities are not finite in the moving-mesh "
                       "grid update at time " +
                       Utilities::to_string(time) +
                       " (dt = " + Utilities::to_string(dt) +
                       "); the time step is above the critical one.");
    velocity.zero_out_ghost_values();
    grid.velocity_constraints.distribute(velocity);
    velocity.update_ghost_values();

    // Stress from v^{n+1/2} in the configuration of t^n (eq. 27-28), then
    // the mesh moves: u^{n+1} = u^n + dt v^{n+1/2} (eq. 9).
    update_stress(mesh_velocity, dt);
    displacement.zero_out_ghost_values();
    displacement.add(dt, mesh_velocity);
    displacement.update_ghost_values();

    // The points ride on the mesh: x_p = X_p + sum N u, v_p = sum N v.
    const unsigned int                   n_dofs = grid.fe.n_dofs_per_cell();
    std::vector<types::global_dof_index> dof_indices(n_dofs);
    Q1Shape<dim>                         shape;
    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        cell->get_dof_indices(dof_indices);
        const auto u         = cell_values<dim, n_vertices>(displacement,
                                                    dof_indices,
                                                    grid.local_dof);
        const auto v         = cell_values<dim, n_vertices>(mesh_velocity,
                                                    dof_indices,
                                                    grid.local_dof);
        const auto inverse_h = inverse_extents<dim>(cell);
        for (auto &particle : points.handler.particles_in_cell(cell))
          {
            ArrayView<double> props = particle.get_properties();
            shape.evaluate(particle.get_reference_location(), inverse_h);
            Point<dim> x;
            for (unsigned int c = 0; c < dim; ++c)
              {
                x[c]                       = props[Props::initial_position + c];
                props[Props::velocity + c] = 0;
              }
            for (unsigned int w = 0; w < n_vertices; ++w)
              for (unsigned int c = 0; c < dim; ++c)
                {
                  x[c] += shape.value[w] * u[w][c];
                  props[Props::velocity + c] += shape.value[w] * v[w][c];
                }
            particle.set_location(x);
          }
      }
  }

  template class ExplicitMPM<1>;
  template class ExplicitMPM<2>;
  template class ExplicitMPM<3>;
} // namespace impm
