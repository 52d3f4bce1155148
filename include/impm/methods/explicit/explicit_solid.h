#pragma once

#include <impm/methods/interface.h>

namespace impm
{
  namespace Methods
  {
    /**
     * `Method = explicit`: the explicit MPM of seed 2 section 2 for a linear
     * elastic solid, in the scheme of `Time stepping/Scheme` (USF, USL,
     * MUSL or the moving mesh of section 2.2), with the time step of a
     * critical time step formula (CriticalTimeStep).
     */
    template <int dim>
    class ExplicitSolid : public Interface<dim>
    {
    public:
      explicit ExplicitSolid(const Scene<dim> &scene);

      std::string
      description() const override;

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
