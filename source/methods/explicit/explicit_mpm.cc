#include <deal.II/base/mpi.h>

#include <deal.II/lac/vector.h>

#include <impm/core/exceptions.h>
#include <impm/methods/explicit/explicit_mpm.templates.h>
#include <impm/particles/particle_properties.h>
#include <impm/core/phase_timer.h>
#include <impm/methods/explicit/deformed_cell.h>
#include <impm/particles/shape_functions.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace impm
{
  // The transfers (P2G, grid update, G2P, stress update) and the steps that
  // call them stay in one translation unit: with -O3 the compiler clones
  // particle_to_grid() and grid_to_particles() for the constant arguments
  // of each call in step() and vectorizes each clone on its own; split into
  // files they run the generic version and the round-off changes (measured:
  // tests/fail_impact_usl_original, doc/architecture.md).

  template <int dim>
  void
  ExplicitMPM<dim>::particle_to_grid(const bool forces,
                                     const bool collect_time_step_sums)
  {
    // The contact's work in an instance of its own: the loop without it
    // stays as fast as before it.
    if (contact == nullptr)
      particle_to_grid_of<false>(forces, collect_time_step_sums);
    else
      particle_to_grid_of<true>(forces, collect_time_step_sums);
  }

  template <int dim>
  template <bool with_contact>
  void
  ExplicitMPM<dim>::particle_to_grid_of(const bool forces,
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
    constexpr bool normals = with_contact;
    const bool     filtered =
      with_contact && body_filter != numbers::invalid_unsigned_int;
    for (Vector *field :
         {&mass, &momentum, &force, &viscous_diagonal, &mass_gradient})
      {
        if ((field == &viscous_diagonal && !viscous_floor) ||
            (field == &mass_gradient && !normals))
          continue;
        for (const unsigned int i : active)
          field->local_element(i) = 0;
        field->zero_out_ghost_values();
      }
    const bool stress_force = forces && internal_force != InternalForce::none;

    std::vector<types::global_dof_index> dof_indices(n_dofs);
    dealii::Vector<double> local_mass(n_dofs), local_momentum(n_dofs),
      local_force(n_dofs), local_diagonal(n_dofs), local_gradient(n_dofs);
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
        std::array<std::array<double, n_vertices>, dim> p{}, f{}, g{};
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const double    *props     = particle.get_properties().data();
            if (filtered && Bodies<dim>::body_of(props) != body_filter)
              continue; // another body's pass (each_body)
            const Point<dim> reference = particle.get_reference_location();
            shape.evaluate(reference, inverse_h);
            if (moving_mesh_started)
              internal::map_gradients_to_deformed_cell<dim, n_vertices>(shape.gradient,
                                                              u_cell);
            const double m_p = props[Props::mass];
            const double V_p = props[Props::volume];
            if (collect) // the critical time step's sums, in the same pass
              time_step_sums->add_point(c, reference, props);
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
                      if (normals)
                        mass_gradient(i) += m_p * gimp_weights.gradient[k][a];
                      if (!forces)
                        continue;
                      double div = 0;
                      for (unsigned int b = 0; b < dim; ++b)
                        div += sigma[a][b] * gimp_weights.gradient[k][b];
                      force(i) += mN * body_force[a] - V_p * div; // eq. 14-15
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
            if (normals)
              for (unsigned int a = 0; a < dim; ++a)
                for (unsigned int v = 0; v < n_vertices; ++v)
                  g[a][v] += m_p * shape.gradient[a][v];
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
                      f[a][v] += mN[v] * body_force[a] - div;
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
                  if (normals)
                    mass_gradient.local_element(i) += g[a][v];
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
              if (normals)
                local_gradient[i] = g[a][v];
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
        if (normals)
          grid.hanging_node_constraints.distribute_local_to_global(
            local_gradient, dof_indices, mass_gradient);
      }
    mass.compress(VectorOperation::add);
    momentum.compress(VectorOperation::add);
    force.compress(VectorOperation::add);
    if (viscous_floor)
      viscous_diagonal.compress(VectorOperation::add);
    if (normals)
      mass_gradient.compress(VectorOperation::add);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_grid(const double dt,
                                const double time,
                                Vector      *wall_free_hanging)
  {
    PhaseTimer   phase(timer, "grid update");
    unsigned int n_bad = 0;
    // Outside the region every entry is zero, velocities included.
    // Mass damping, backward Euler in it (mass_damping's comment).
    const double damping = 1. / (1. + mass_damping * dt);
    point_damping        = 1. - damping;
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
            if (m_update == m)
              velocity_new.local_element(k) =
                (v_old + dt * force.local_element(k) / m) * damping;
            else
              {
                // The floor holds the internal force only: the body force
                // m b (eq. 8 summed over the points) accelerates the node
                // by b whatever its mass. Under the floor too, the surface
                // nodes of a viscous wave fell slower than gravity and the
                // wave was 50 % slow (doc/incompressible_mpm.md, "The
                // viscous mass floor"). Owned dofs are numbered vertex by
                // vertex, component fastest (reinit_nodal_fields checks it).
                const double b = body_force[k % dim];
                velocity_new.local_element(k) =
                  v_old + dt * (b + (force.local_element(k) - m * b) / m_update);
              }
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
    if (wall_free_hanging != nullptr)
      {
        Vector &v = *wall_free_hanging;
        v.zero_out_ghost_values();
        for (unsigned int a = 0; a < n_active_owned; ++a)
          v.local_element(active[a]) = velocity_new.local_element(active[a]);
        grid.local_hanging_node_constraints.distribute(v);
        v.update_ghost_values();
      }
    grid.local_hanging_node_constraints.distribute(velocity_old);
    grid.local_velocity_constraints.distribute(velocity_new);
    velocity_old.update_ghost_values();
    velocity_new.update_ghost_values();
  }

  template <int dim>
  void
  ExplicitMPM<dim>::grid_to_particles(const double dt,
                                      const bool   with_stress,
                                      const bool   locate)
  {
    // USL's stress update is timed with the G2P pass it is part of.
    PhaseTimer phase(timer, "G2P");
    using Props = ParticleProperties<dim>;
    InvertedVolumes inverted;
    std::array<bool, 2 * dim> wall;
    for (unsigned int f = 0; f < 2 * dim; ++f)
      wall[f] = grid.boundary_types[f] != BoundaryType::free &&
                grid.boundary_types[f] != BoundaryType::open;

    const auto update = [&](const unsigned int          c,
                            particle_iterator          &it,
                            const PointGridValues<dim> &values) {
      double *props = it->get_properties().data();
      // USL: the stress from the new grid velocity with the shape
      // functions N^n of the step's start, before the point moves.
      if (with_stress)
        update_particle_stress(
          props, values.gradient, dt, it->get_id(), inverted);
      // FLIP velocity and position in the new grid velocity (seed 1
      // eq. 16-17; seed 2 eq. 9). With mass damping, the point's own
      // velocity is damped as the grid's was: v_p + increment + k (sum_I
      // N_Ip v_I^old - v_p) is (v_p + dt sum_I N_Ip f_I / m_I) / (1 + c dt);
      // the FLIP increment alone would keep the part of v_p that the grid
      // does not see (mass_damping's comment).
      for (unsigned int a = 0; a < dim; ++a)
        props[Props::velocity + a] +=
          values.increment[a] +
          point_damping * (values.velocity[a] - values.increment[a] -
                           props[Props::velocity + a]);
      // A wall with a velocity condition is not crossed: a point near it
      // may still step past it by a little, with GIMP (whose weights reach
      // past the wall nodes) or a large CFL number.
      Point<dim> x = it->get_location() + dt * values.velocity;
      for (unsigned int d = 0; d < dim; ++d)
        {
          if (wall[2 * d] && x[d] < grid.lower_corner[d] &&
              grid.holds_at_wall(2 * d, x))
            x[d] = grid.lower_corner[d];
          if (wall[2 * d + 1] && x[d] > grid.upper_corner[d] &&
              grid.holds_at_wall(2 * d + 1, x))
            x[d] = grid.upper_corner[d];
        }
      it->set_location(x);
      if (locate && !MaterialPoints<dim>::locate_in_cell(*it,
                                                         cells.lower[c],
                                                         cells.extents[c]))
        leaving.push_back(it);
    };
    constexpr unsigned int moving = GridValues::value | GridValues::increment;
    if (with_stress)
      for_each_point<moving | GridValues::gradient>(velocity_new,
                                                    &velocity_old,
                                                    update);
    else
      for_each_point<moving>(velocity_new, &velocity_old, update);
    if (with_stress)
      check_volumes(inverted, dt);
  }

  template <int dim>
  inline void
  ExplicitMPM<dim>::update_particle_stress(
    double                     *props,
    const Tensor<2, dim>       &velocity_gradient,
    const double                dt,
    const types::particle_index id,
    InvertedVolumes            &inverted) const
  {
    using Props                         = ParticleProperties<dim>;
    constexpr unsigned int n_components = Props::n_tensor_components;
    double                *stress       = props + Props::stress;
    const BodyModel       &body =
      body_models[body_models.size() == 1 ? 0 : Bodies<dim>::body_of(props)];
    const auto *const hyperelastic = body.hyperelastic;
    const auto *const elastic      = body.elastic;
    const auto *const fluid        = body.fluid;
    // dt tr(L), the small-strain volume change.
    double trace_de = 0;
    for (unsigned int a = 0; a < dim; ++a)
      trace_de += dt * velocity_gradient[a][a];
    if (hyperelastic != nullptr)
      {
        // Finite strain (doc/solids_and_fsi.md): F of the step's end, the
        // volume J V_0 and the stress sigma(F) of the model.
        const Tensor<2, dim> F = Hyperelastic<dim>::updated_deformation_gradient(
          read_deformation_gradient<dim>(props + Props::deformation_gradient),
          velocity_gradient,
          dt);
        write_deformation_gradient(F, props + Props::deformation_gradient);
        const double J       = determinant(F);
        props[Props::volume] = J * props[Props::mass] / body.reference_density;
        if (J > 0)
          write_symmetric_tensor(hyperelastic->cauchy_stress(F), stress);
      }
    else if (fluid == nullptr)
      {
        // Rate form of the linear elastic stress (seed 2 eq. 27-28):
        // d sigma = lambda tr(d eps) I + 2 mu d eps, with the strain
        // increment dt sym(L) in the stored (unrolled) order: diagonal
        // first, then xy, xz, yz.
        double       de[n_components];
        unsigned int k = 0;
        for (unsigned int a = 0; a < dim; ++a, ++k)
          de[k] = dt * velocity_gradient[a][a];
        for (unsigned int a = 0; a < dim; ++a)
          for (unsigned int b = a + 1; b < dim; ++b, ++k)
            de[k] =
              dt * (0.5 * (velocity_gradient[a][b] + velocity_gradient[b][a]));
        props[Props::volume] *= 1. + trace_de;
        for (unsigned int i = 0; i < n_components; ++i)
          stress[i] += (i < dim ? elastic->lambda * trace_de : 0.) +
                       2 * elastic->mu * de[i];
      }
    else
      {
        // WCMPM: the pressure of the equation of state at the particle
        // density (seed 1 eq. 19-20), the viscous stress from the strain
        // rate (eq. 24).
        props[Props::volume] *= 1. + trace_de;
        SymmetricTensor<2, dim> sigma;
        if (fluid->viscosity > 0)
          sigma = fluid->deviatoric_stress(symmetrize(velocity_gradient));
        const double p =
          fluid->pressure(props[Props::mass] / props[Props::volume]);
        for (unsigned int a = 0; a < dim; ++a)
          sigma[a][a] -= p;
        write_symmetric_tensor(sigma, stress);
      }
    if (!(props[Props::volume] > 0) || !std::isfinite(props[Props::volume]))
      if (inverted.n++ == 0)
        inverted.first = id;
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_point_stress(double                     *properties,
                                        const Tensor<2, dim>       &L,
                                        const double                dt,
                                        const types::particle_index id,
                                        InvertedVolumes &inverted) const
  {
    update_particle_stress(properties, L, dt, id, inverted);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::check_volumes(const InvertedVolumes &inverted,
                                  const double           dt) const
  {
    const unsigned int n_inverted =
      Utilities::MPI::sum(inverted.n, grid.communicator);
    if (n_inverted == 0)
      return;
    const auto ids =
      Utilities::MPI::all_gather(grid.communicator,
                                 std::make_pair(inverted.n, inverted.first));
    std::ostringstream message;
    message
      << "the volume of " << n_inverted
      << " material point(s) is no longer positive and finite (first: id ";
    for (const auto &[n, id] : ids)
      if (n > 0)
        {
          message << id;
          break;
        }
    message << ") after a step of dt = " << dt
            << ": the step is unstable; lower the CFL number, use Scheme "
               "= MUSL, or, where a node has a small mass (a lone point, a "
               "point near a node), Time stepping/Critical time step "
               "formula = two cell (doc/critical_time_step.md).";
    throw RunFailure(message.str());
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_stress(const Vector &grid_velocity,
                                  const double  dt,
                                  const bool    locate)
  {
    PhaseTimer      phase(timer, "stress update");
    InvertedVolumes inverted;
    const auto update = [&](const unsigned int          c,
                            particle_iterator          &it,
                            const PointGridValues<dim> &values) {
      update_particle_stress(
        it->get_properties().data(), values.gradient, dt, it->get_id(), inverted);
      if (locate && !MaterialPoints<dim>::locate_in_cell(*it,
                                                         cells.lower[c],
                                                         cells.extents[c]))
        leaving.push_back(it);
    };
    if (moving_mesh_started)
      for_each_point<GridValues::gradient | GridValues::moved_cell>(
        grid_velocity, nullptr, update);
    else
      for_each_point<GridValues::gradient>(grid_velocity, nullptr, update);
    check_volumes(inverted, dt);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::grid_velocity_from_momentum()
  {
    PhaseTimer phase(timer, "grid update");
    for (unsigned int a = 0; a < n_active_owned; ++a)
      {
        const unsigned int k = active[a];
        const double       m = mass.local_element(k);
        velocity_stress.local_element(k) =
          m > 0 ? momentum.local_element(k) / m : 0.;
      }
    grid.local_velocity_constraints.distribute_and_import(velocity_stress);
  }

  template <int dim>
  template <typename Pass>
  inline void
  ExplicitMPM<dim>::each_body(Pass &&pass)
  {
    if (contact == nullptr)
      {
        pass();
        return;
      }
    const auto swap = [this](BodyFields &body) {
      mass.swap(body.mass);
      momentum.swap(body.momentum);
      force.swap(body.force);
      velocity_old.swap(body.velocity_old);
      velocity_new.swap(body.velocity_new);
      velocity_stress.swap(body.velocity_stress);
      mass_gradient.swap(body.mass_gradient);
    };
    for (unsigned int b = 0; b < body_fields.size(); ++b)
      {
        swap(body_fields[b]);
        body_filter = b;
        pass();
        body_filter = numbers::invalid_unsigned_int;
        swap(body_fields[b]);
      }
  }

  template <int dim>
  void
  ExplicitMPM<dim>::correct_contact(Vector BodyFields::*velocity)
  {
    if (contact == nullptr)
      return;
    PhaseTimer phase(timer, "contact");
    std::vector<typename MultiVelocityContact<dim>::BodyNodes> nodes;
    for (unsigned int b = 0; b < body_fields.size(); ++b)
      nodes.push_back({body_models[b].reference_density,
                       &body_fields[b].mass,
                       &body_fields[b].mass_gradient,
                       &(body_fields[b].*velocity)});
    contact->correct(nodes, active.data(), n_active_owned, node_volume);
    // The velocity conditions hold after the correction too.
    for (BodyFields &body : body_fields)
      grid.local_velocity_constraints.distribute_and_import(body.*velocity);
  }

  template <int dim>
  void
  ExplicitMPM<dim>::sum_body_fields()
  {
    if (contact == nullptr)
      return;
    PhaseTimer phase(timer, "contact");
    mass.zero_out_ghost_values();
    for (unsigned int a = 0; a < n_active_owned; ++a)
      {
        const unsigned int k = active[a];
        double             m = 0, p = 0;
        for (const BodyFields &body : body_fields)
          {
            m += body.mass.local_element(k);
            p += body.mass.local_element(k) * body.velocity_new.local_element(k);
          }
        mass.local_element(k)         = m;
        velocity_new.local_element(k) = m > 0 ? p / m : 0.;
      }
    grid.local_velocity_constraints.distribute_and_import(velocity_new);
  }

  template <int dim>
  double
  ExplicitMPM<dim>::step(const StressUpdateScheme       scheme,
                         const std::function<double()> &choose_time_step,
                         const double                   time)
  {
    if (time_step_sums != nullptr)
      time_step_sums->begin_sums(grid.get_triangulation(),
                                 bodies,
                                 time_step_sums->formula);
    // After the first P2G, which collects the formula's sums: dt, Delta t^n
    // of eq. 10 for the velocities, and Delta t^{n-1/2} for USF's stress,
    // which takes the particles from t^{n-1} to t^n.
    update_active_region();
    leaving.clear();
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
        // With contact each pass runs once per body (each_body), and the
        // bodies' grid velocities are corrected where they meet before a
        // pass reads them.
        case StressUpdateScheme::USF:
          each_body([&] { particle_to_grid(/*forces=*/false, /*collect=*/true); });
          choose();
          each_body([&] { grid_velocity_from_momentum(); });
          correct_contact(&BodyFields::velocity_stress);
          each_body([&] { update_stress(velocity_stress, dt_previous); });
          each_body([&] { particle_to_grid(/*forces=*/true); });
          each_body([&] { update_grid(dt_velocity, time); });
          correct_contact(&BodyFields::velocity_new);
          each_body([&] {
            grid_to_particles(dt, /*with_stress=*/false, /*locate=*/true);
          });
          break;
        case StressUpdateScheme::USL:
          each_body([&] { particle_to_grid(/*forces=*/true, /*collect=*/true); });
          choose();
          each_body([&] { update_grid(dt_velocity, time); });
          correct_contact(&BodyFields::velocity_new);
          // G2P and the stress from the new grid velocity in one pass.
          each_body([&] {
            grid_to_particles(dt, /*with_stress=*/true, /*locate=*/true);
          });
          break;
        case StressUpdateScheme::MUSL:
          each_body([&] { particle_to_grid(/*forces=*/true, /*collect=*/true); });
          choose();
          each_body([&] { update_grid(dt_velocity, time); });
          correct_contact(&BodyFields::velocity_new);
          each_body([&] { grid_to_particles(dt); });
          // Remap the updated particle momentum with the same N^n (eq. 48).
          each_body([&] {
            particle_to_grid(/*forces=*/false);
            grid_velocity_from_momentum();
          });
          correct_contact(&BodyFields::velocity_stress);
          each_body(
            [&] { update_stress(velocity_stress, dt, /*locate=*/true); });
          break;
      }
    sum_body_fields();
    previous_dt = dt;
    // The last pass located the points that stayed in their cells.
    PhaseTimer phase(timer, "sort");
    points.relocate(grid, cells, time + dt, leaving);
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
    unsigned int n_bad   = 0;
    const double damping = 1. / (1. + mass_damping * dt_velocity);
    for (unsigned int k = 0; k < mass.locally_owned_size(); ++k)
      {
        const double m = mass.local_element(k);
        velocity.local_element(k) =
          m > 0 ? (velocity.local_element(k) +
                   dt_velocity * force.local_element(k) / m) *
                    damping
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
    grid.local_velocity_constraints.distribute_and_import(velocity);

    // Stress from v^{n+1/2} in the configuration of t^n (eq. 27-28), then
    // the mesh moves: u^{n+1} = u^n + dt v^{n+1/2} (eq. 9).
    update_stress(mesh_velocity, dt);
    displacement.zero_out_ghost_values();
    displacement.add(dt, mesh_velocity);
    displacement.update_ghost_values();

    // The points ride on the mesh: x_p = X_p + sum N u, v_p = sum N v.
    Q1Shape<dim> shape;
    for (const unsigned int c : occupied)
      {
        const auto &cell      = cells.cells[c];
        const auto  u         = cell_values(displacement, cell_dofs[c]);
        const auto  v         = cell_values(mesh_velocity, cell_dofs[c]);
        const auto  inverse_h = inverse_extents(c);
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
                  x[c] += shape.value[w] * u[c][w];
                  props[Props::velocity + c] += shape.value[w] * v[c][w];
                }
            particle.set_location(x);
          }
      }
  }

  template class ExplicitMPM<1>;
  template class ExplicitMPM<2>;
  template class ExplicitMPM<3>;
} // namespace impm
