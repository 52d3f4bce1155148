#include <impm/methods/wcmpm/weakly_compressible.h>
#include <impm/particles/particle_properties.h>

namespace impm
{
  namespace Methods
  {
    template <int dim>
    WeaklyCompressible<dim>::WeaklyCompressible(const Scene<dim> &scene,
                                                ParameterHandler &prm)
        : Explicit<dim>(scene, prm)
        , fluid(dynamic_cast<const NewtonianFluid<dim> &>(scene.bodies[0]))
    {}

    template <int dim>
    std::string
    WeaklyCompressible<dim>::description() const
    {
      return "WCMPM (" +
             stress_update_scheme_name(this->scene.time_stepping.scheme) + ")";
    }

    template <int dim>
    void
    WeaklyCompressible<dim>::update_free_surface()
    {
      this->scene.level_set.compute(this->scene.cells, this->scene.points);
    }

    template <int dim>
    void
    WeaklyCompressible<dim>::update_cell_fields()
    {
      auto &cells  = this->scene.cells;
      auto &points = this->scene.points;
      this->scene.update_cell_table();
      update_free_surface();
      using Props = ParticleProperties<dim>;
      cell_pressure.assign(cells.n_cells(), 0.);
      for (const unsigned int c : cells.owned_cells)
        {
          const auto &cell = cells.cells[c];
          const auto  n    = points.handler.n_particles_in_cell(cell);
          if (n == 0)
            continue;
          double sum = 0;
          for (const auto &particle : points.handler.particles_in_cell(cell))
            sum -= trace(read_symmetric_tensor<dim>(
                     &particle.get_properties()[Props::stress])) /
                   dim;
          cell_pressure[c] = sum / n;
        }
      cells.exchange_to_ghosts(cell_pressure);
    }

    template <int dim>
    double
    WeaklyCompressible<dim>::stable_time_step()
    {
      // The acoustic wave's critical step, and the explicit viscous limit.
      const auto  &scene = this->scene;
      const double dt    = Explicit<dim>::stable_time_step();
      if (scene.time_stepping.fixed_time_step == 0)
        return std::min(dt,
                        scene.time_stepping.cfl_number *
                          fluid.viscous_time_step(
                            scene.adaptive.finest_cell_size(scene.grid)));
      return dt;
    }

    template <int dim>
    void
    WeaklyCompressible<dim>::fill_state(SimulationState<dim> &state) const
    {
      Explicit<dim>::fill_state(state);
      state.cells     = &this->scene.cells;
      state.level_set = &this->scene.level_set;
      state.pressure  = &cell_pressure;
    }

    template class WeaklyCompressible<1>;
    template class WeaklyCompressible<2>;
    template class WeaklyCompressible<3>;
  } // namespace Methods
} // namespace impm
