#pragma once

#include <impm/methods/interface.h>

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
      explicit Explicit(const Scene<dim> &scene);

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
    };
  } // namespace Methods
} // namespace impm
