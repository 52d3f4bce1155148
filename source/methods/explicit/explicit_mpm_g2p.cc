// ExplicitMPM: G2P and the stress update (seed 2 eq. 9, 27-28), the
// second half of a step.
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
  void
  ExplicitMPM<dim>::grid_to_particles(const double dt,
                                      const bool   with_stress,
                                      const bool   locate)
  {
    // USL's stress update is timed with the G2P pass it is part of.
    PhaseTimer phase(timer, "G2P");
    using Props = ParticleProperties<dim>;
    Q1Shape<dim>    shape;
    InvertedVolumes inverted;
    if (locate)
      leaving.clear();
    std::array<bool, 2 * dim> wall;
    for (unsigned int f = 0; f < 2 * dim; ++f)
      wall[f] = grid.boundary_types[f] != BoundaryType::free &&
                grid.boundary_types[f] != BoundaryType::open;

    for (const unsigned int c : occupied)
      {
        const auto &cell      = cells.cells[c];
        const auto &ld        = cell_dofs[c];
        const auto  inverse_h = inverse_extents(c);
        const auto  v_new     = cell_values(velocity_new, ld);
        auto        dv        = cell_values(velocity_old, ld);
        for (unsigned int a = 0; a < dim; ++a)
          for (unsigned int v = 0; v < n_vertices; ++v)
            dv[a][v] = v_new[a][v] - dv[a][v];

        const auto range = points.handler.particles_in_cell(cell);
        for (auto it = range.begin(); it != range.end(); ++it)
          {
            auto          &particle = *it;
            double        *props    = particle.get_properties().data();
            Tensor<1, dim> increment, grid_velocity;
            Tensor<2, dim> velocity_gradient;
            if (gimp != nullptr)
              {
                evaluate_gimp(c, particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int a = 0; a < dim; ++a)
                    {
                      const auto   i = gimp_weights.dofs[k][a];
                      const double v = velocity_new(i);
                      grid_velocity[a] += gimp_weights.value[k] * v;
                      increment[a] +=
                        gimp_weights.value[k] * (v - velocity_old(i));
                      if (with_stress)
                        for (unsigned int b = 0; b < dim; ++b)
                          velocity_gradient[a][b] +=
                            v * gimp_weights.gradient[k][b];
                    }
              }
            else
              {
                shape.evaluate(particle.get_reference_location(), inverse_h);
                for (unsigned int a = 0; a < dim; ++a)
                  for (unsigned int v = 0; v < n_vertices; ++v)
                    {
                      increment[a] += shape.value[v] * dv[a][v];
                      grid_velocity[a] += shape.value[v] * v_new[a][v];
                    }
                if (with_stress)
                  for (unsigned int a = 0; a < dim; ++a)
                    for (unsigned int b = 0; b < dim; ++b)
                      for (unsigned int v = 0; v < n_vertices; ++v)
                        velocity_gradient[a][b] +=
                          v_new[a][v] * shape.gradient[b][v];
              }
            // USL: the stress from the new grid velocity with the shape
            // functions N^n of the step's start, before the point moves.
            if (with_stress)
              update_particle_stress(props,
                                     velocity_gradient,
                                     dt,
                                     particle.get_id(),
                                     inverted);
            // FLIP velocity and position in the new grid velocity (seed 1
            // eq. 16-17; seed 2 eq. 9).
            for (unsigned int a = 0; a < dim; ++a)
              props[Props::velocity + a] += increment[a];
            // A wall with a velocity condition is not crossed: a point
            // near it may still step past it by a little, with GIMP (whose
            // weights reach past the wall nodes) or a large CFL number.
            Point<dim> x = particle.get_location() + dt * grid_velocity;
            for (unsigned int d = 0; d < dim; ++d)
              {
                if (wall[2 * d] && x[d] < grid.lower_corner[d])
                  x[d] = grid.lower_corner[d];
                if (wall[2 * d + 1] && x[d] > grid.upper_corner[d])
                  x[d] = grid.upper_corner[d];
              }
            particle.set_location(x);
            if (locate &&
                !MaterialPoints<dim>::locate_in_cell(particle,
                                                     cells.lower[c],
                                                     cells.extents[c]))
              leaving.push_back(it);
          }
      }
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
    // The strain increment dt sym(L) in the stored (unrolled) order:
    // diagonal first, then xy, xz, yz.
    double       de[n_components];
    double       trace_de = 0;
    unsigned int k        = 0;
    for (unsigned int a = 0; a < dim; ++a, ++k)
      {
        de[k] = dt * velocity_gradient[a][a];
        trace_de += de[k];
      }
    for (unsigned int a = 0; a < dim; ++a)
      for (unsigned int b = a + 1; b < dim; ++b, ++k)
        de[k] =
          dt * (0.5 * (velocity_gradient[a][b] + velocity_gradient[b][a]));

    double *stress = props + Props::stress;
    props[Props::volume] *= 1. + trace_de;
    if (fluid == nullptr)
      {
        // Rate form of the linear elastic stress (seed 2 eq. 27-28):
        // d sigma = lambda tr(d eps) I + 2 mu d eps.
        for (unsigned int i = 0; i < n_components; ++i)
          stress[i] += (i < dim ? elastic->lambda * trace_de : 0.) +
                       2 * elastic->mu * de[i];
      }
    else
      {
        // WCMPM: the pressure of the equation of state at the particle
        // density (seed 1 eq. 19-20), the viscous stress from the strain
        // rate (eq. 24).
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
            << ": the step is unstable; lower the CFL number or use Scheme "
               "= MUSL.";
    throw RunFailure(message.str());
  }

  template <int dim>
  void
  ExplicitMPM<dim>::update_stress(const Vector &grid_velocity,
                                  const double  dt,
                                  const bool    locate)
  {
    PhaseTimer      phase(timer, "stress update");
    Q1Shape<dim>    shape;
    InvertedVolumes inverted;
    if (locate)
      leaving.clear();

    for (const unsigned int c : occupied)
      {
        const auto &cell      = cells.cells[c];
        const auto &ld        = cell_dofs[c];
        const auto  inverse_h = inverse_extents(c);
        std::array<std::array<double, n_vertices>, dim> u_cell{};
        if (moving_mesh_started)
          u_cell = cell_values(displacement, ld);
        const auto v_grid = cell_values(grid_velocity, ld);

        const auto range = points.handler.particles_in_cell(cell);
        for (auto it = range.begin(); it != range.end(); ++it)
          {
            auto          &particle = *it;
            Tensor<2, dim> velocity_gradient;
            if (gimp != nullptr)
              {
                evaluate_gimp(c, particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int a = 0; a < dim; ++a)
                    for (unsigned int b = 0; b < dim; ++b)
                      velocity_gradient[a][b] +=
                        grid_velocity(gimp_weights.dofs[k][a]) *
                        gimp_weights.gradient[k][b];
              }
            else
              {
                // The reference location is that of the step's start (the
                // sort comes last), so these are the shape functions N^n.
                shape.evaluate(particle.get_reference_location(), inverse_h);
                if (moving_mesh_started)
                  internal::map_gradients_to_deformed_cell<dim, n_vertices>(
                    shape.gradient,
                    u_cell);
                for (unsigned int a = 0; a < dim; ++a)
                  for (unsigned int b = 0; b < dim; ++b)
                    for (unsigned int v = 0; v < n_vertices; ++v)
                      velocity_gradient[a][b] +=
                        v_grid[a][v] * shape.gradient[b][v];
              }
            update_particle_stress(particle.get_properties().data(),
                                   velocity_gradient,
                                   dt,
                                   particle.get_id(),
                                   inverted);
            if (locate &&
                !MaterialPoints<dim>::locate_in_cell(particle,
                                                     cells.lower[c],
                                                     cells.extents[c]))
              leaving.push_back(it);
          }
      }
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
    velocity_stress.zero_out_ghost_values();
    grid.local_velocity_constraints.distribute(velocity_stress);
    velocity_stress.update_ghost_values();
  }

  // The class is instantiated in explicit_mpm.cc; these are its members
  // defined here.
#define IMPM_INSTANTIATE(dim)                                                 \
  template void ExplicitMPM<dim>::grid_to_particles(const double,             \
                                                    const bool,               \
                                                    const bool);              \
  template void ExplicitMPM<dim>::check_volumes(const InvertedVolumes &,      \
                                                const double) const;          \
  template void ExplicitMPM<dim>::update_stress(const Vector &,               \
                                                const double,                 \
                                                const bool);                  \
  template void ExplicitMPM<dim>::grid_velocity_from_momentum();
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
