#pragma once

#include <impm/materials/newtonian_fluid.h>
#include <impm/methods/explicit/explicit_method.h>

#include <vector>

namespace impm
{
  namespace Methods
  {
    /**
     * `Method = WCMPM`: the weakly compressible MPM of seed 1 section 2, the
     * explicit method (seed 2 section 2, in the scheme of `Time stepping/
     * Scheme`) with the stress sigma = -p(rho) I + 2 mu dev(D) of the
     * fluid's equation of state (eq. 19-20, 24; ExplicitMPM picks it from
     * the material model); uGIMP with `Interpolation = GIMP` (WCGIMP). The
     * time step is the critical one of the acoustic wave, rho_0 c^2 as the
     * wave modulus, and the explicit viscous limit.
     */
    template <int dim>
    class WeaklyCompressible : public Explicit<dim>
    {
    public:
      WeaklyCompressible(const Scene<dim> &scene, ParameterHandler &prm);

      std::string
      description() const override;

      /// Cell types and the level set of the points; the mean particle
      /// pressure per cell (for output).
      void
      update_cell_fields() override;

      void
      update_free_surface() override;

      double
      stable_time_step() override;

      void
      fill_state(SimulationState<dim> &state) const override;

    private:
      const NewtonianFluid<dim> &fluid;
      /// The mean particle pressure -tr(sigma) / dim per cell.
      std::vector<double> cell_pressure;
    };
  } // namespace Methods
} // namespace impm
