#include <impm/methods/explicit/explicit_method.h>

namespace impm
{
  namespace Methods
  {
    template <int dim>
    Explicit<dim>::Explicit(const Scene<dim> &scene, ParameterHandler &prm)
        : Interface<dim>(scene)
    {
      if (MultiVelocityContact<dim>::is_enabled(prm))
        {
          contact = std::make_unique<MultiVelocityContact<dim>>();
          contact->parse_parameters(prm);
          this->mpm.contact = contact.get();
        }
      // The formula's per-cell sums come with the step's first P2G.
      if (scene.time_stepping.fixed_time_step == 0)
        this->mpm.time_step_sums = &scene.time_stepping;
      this->mpm.mass_damping = scene.time_stepping.mass_damping;
    }

    template <int dim>
    std::string
    Explicit<dim>::description() const
    {
      return "explicit MPM (" +
             stress_update_scheme_name(this->scene.time_stepping.scheme) + ")";
    }

    template <int dim>
    void
    Explicit<dim>::update_cell_fields()
    {
      // Called after the set-up and every change of the grid (and before
      // each output), so the lattice is never older than the grid.
      if (this->scene.points.gimp)
        this->scene.update_cell_table();
    }

    template <int dim>
    double
    Explicit<dim>::stable_time_step()
    {
      TimerOutput::Scope phase(this->scene.timer, "time step");
      auto &mpm = this->mpm;
      return this->scene.time_stepping.time_step(
        this->scene.grid,
        this->scene.points,
        this->scene.bodies,
        mpm.moving_mesh_started ? &mpm.displacement : nullptr,
        /*use_collected_sums=*/true);
    }

    template <int dim>
    double
    Explicit<dim>::step(const std::function<double()> &choose_time_step,
                        const double                   time)
    {
      return this->mpm.step(this->scene.time_stepping.scheme,
                            choose_time_step,
                            time);
    }

    template <int dim>
    bool
    Explicit<dim>::uses_critical_time_step() const
    {
      return this->scene.time_stepping.fixed_time_step == 0;
    }

    template class Explicit<1>;
    template class Explicit<2>;
    template class Explicit<3>;
  } // namespace Methods
} // namespace impm
