// ExplicitMPM: one step of the USF, USL and MUSL schemes and of the moving
// mesh (seed 2 section 2, Fig. 2).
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
  double
  ExplicitMPM<dim>::step(const StressUpdateScheme       scheme,
                         const std::function<double()> &choose_time_step,
                         const double                   time)
  {
    if (time_step_sums != nullptr)
      time_step_sums->begin_sums(grid.get_triangulation(),
                                 model,
                                 time_step_sums->formula);
    // After the first P2G, which collects the formula's sums: dt, Delta t^n
    // of eq. 10 for the velocities, and Delta t^{n-1/2} for USF's stress,
    // which takes the particles from t^{n-1} to t^n.
    update_active_region();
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
          grid_to_particles(dt, /*with_stress=*/false, /*locate=*/true);
          break;
        case StressUpdateScheme::USL:
          particle_to_grid(/*forces=*/true, /*collect=*/true);
          choose();
          update_grid(dt_velocity, time);
          // G2P and the stress from the new grid velocity in one pass.
          grid_to_particles(dt, /*with_stress=*/true, /*locate=*/true);
          break;
        case StressUpdateScheme::MUSL:
          particle_to_grid(/*forces=*/true, /*collect=*/true);
          choose();
          update_grid(dt_velocity, time);
          grid_to_particles(dt);
          // Remap the updated particle momentum with the same N^n (eq. 48).
          particle_to_grid(/*forces=*/false);
          grid_velocity_from_momentum();
          update_stress(velocity_stress, dt, /*locate=*/true);
          break;
      }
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
    grid.local_velocity_constraints.distribute(velocity);
    velocity.update_ghost_values();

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

  // The class is instantiated in explicit_mpm.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                              \
  template double ExplicitMPM<dim>::step(const StressUpdateScheme,         \
                                         const std::function<double()> &,  \
                                         const double);                    \
  template void ExplicitMPM<dim>::step_moving_mesh(                        \
    const std::function<void()> &, const double &, const double &, const double);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
