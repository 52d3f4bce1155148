#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/symmetric_tensor.h>

#include <impm/materials/material_model.h>

#include <cmath>

namespace impm
{
  using namespace dealii;

  /// The artificial equations of state of the weakly compressible MPM.
  enum class EquationOfState
  {
    Morris, ///< p = c^2 (rho - rho_0) (seed 1 eq. 20, see below)
    Tait    ///< p = p_0 ((rho / rho_0)^7 - 1), p_0 = c^2 rho_0 / 7 (eq. 19)
  };

  /**
   * The Newtonian fluid of seed 1 section 3.1: deviatoric stress
   * s = 2 mu dev(D) (eq. 24) from the strain rate D; in the weakly
   * compressible method (WCMPM, section 2) also the pressure from the
   * density by an artificial equation of state with the numerical `Sound
   * speed` c.
   *
   * Morris' state equation is written p = c^2 rho in the paper (eq. 20); the
   * constant part c^2 rho_0 is a uniform background pressure that cancels in
   * the interior but acts as a spurious outward traction of c^2 rho_0
   * (2.5 MPa for water at c = 50 m/s) on every free surface, so impm uses the
   * gauge form p = c^2 (rho - rho_0), whose gradient is the same.
   */
  template <int dim>
  class NewtonianFluid final : public MaterialModel<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);

    std::string
    name() const override
    {
      return "Newtonian fluid";
    }

    double
    reference_density() const override
    {
      return density;
    }

    /// rho_0 c^2: the acoustic wave of the equation of state (WCMPM).
    double
    wave_modulus() const override
    {
      return density * sound_speed * sound_speed;
    }

    /// A fluid stores no strain energy.
    double
    strain_energy(const ArrayView<const double> &) const override
    {
      return 0;
    }

    /// Reads subsection Material; throws InputError for bad values.
    void
    parse_parameters(ParameterHandler &prm) override;

    /// s = 2 mu dev(D) (eq. 24).
    SymmetricTensor<2, dim>
    deviatoric_stress(const SymmetricTensor<2, dim> &strain_rate) const
    {
      return 2 * viscosity * deviator(strain_rate);
    }

    /// The pressure of the equation of state at density @p rho.
    double
    pressure(const double rho) const
    {
      if (equation_of_state == EquationOfState::Morris)
        return sound_speed * sound_speed * (rho - density); // eq. 20
      const double p0 = sound_speed * sound_speed * density / 7.;
      return p0 * (std::pow(rho / density, 7.) - 1.); // eq. 19
    }

    /// The explicit viscous limit of the time step for cells of edge @p h,
    /// rho h^2 / (2 dim mu): infinite for an inviscid fluid.
    double
    viscous_time_step(const double h) const;

    /// The explicit capillary limit of the time step for cells of edge
    /// @p h, sqrt(rho h^3 / (4 pi gamma)) (Brackbill, Kothe, Zemach 1992,
    /// with the air's density 0): infinite without surface tension.
    double
    capillary_time_step(const double h) const;

    double          density   = 1000;
    double          viscosity = 0;
    double          surface_tension = 0; ///< gamma (N/m)
    EquationOfState equation_of_state = EquationOfState::Morris;
    double          sound_speed       = 50;
  };
} // namespace impm
