#pragma once

#include <impm/methods/explicit/multi_velocity_contact.h>
#include <impm/methods/interface.h>

#include <memory>

namespace impm
{
  namespace Methods
  {
    /**
     * `Method = explicit`: the explicit MPM of seed 2 section 2 in the
     * scheme of `Time stepping/Scheme` (USF, USL, MUSL or the moving mesh of
     * section 2.2), the stress from the body's material model, with the
     * time step of a critical time step formula (CriticalTimeStep). WCMPM
     * is this method with a fluid's equation of state (WeaklyCompressible).
     */
    template <int dim>
    class Explicit : public Interface<dim>
    {
    public:
      /// With @p prm's Bodies/Contact = multi-velocity, the bodies'
      /// contact (MultiVelocityContact; the Simulator checks the
      /// combination).
      Explicit(const Scene<dim> &scene, ParameterHandler &prm);

      std::string
      description() const override;

      /// With uGIMP, the node lattice of the cell table.
      void
      update_cell_fields() override;

      double
      stable_time_step() override;

      double
      step(const std::function<double()> &choose_time_step,
           const double                   time) override;

      bool
      uses_critical_time_step() const override;

    private:
      std::unique_ptr<MultiVelocityContact<dim>> contact;
    };
  } // namespace Methods
} // namespace impm
