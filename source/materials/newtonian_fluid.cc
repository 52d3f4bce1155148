#include <impm/core/exceptions.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/core/parameter_tools.h>

#include <cmath>
#include <limits>

namespace impm
{
  template <int dim>
  void
  NewtonianFluid<dim>::declare_parameters(ParameterHandler &prm)
  {
    // Density is declared by LinearElastic (declare_material_parameters).
    prm.enter_subsection("Material");
    prm.declare_entry("Viscosity",
                      "0",
                      Patterns::Double(0),
                      "Dynamic viscosity mu (Pa s), >= 0, of the Newtonian "
                      "fluid. With 0 no viscous stress is computed at all.");
    prm.declare_entry("Surface tension coefficient",
                      "0",
                      Patterns::Double(0),
                      "gamma (N/m), >= 0: the free surface carries the "
                      "Laplace pressure gamma kappa (seed 1 eq. 42; iMPM "
                      "only). With 0 no curvature is computed at all.");
    prm.declare_entry(
      "Equation of state",
      "Morris",
      Patterns::Selection("Morris|Tait"),
      "Method = WCMPM only: Morris, p = c^2 (rho - rho_0) (seed 1 eq. 20 in "
      "gauge form), or Tait (Monaghan), p = c^2 rho_0 / 7 ((rho/rho_0)^7 - 1) "
      "(eq. 19).");
    prm.declare_entry("Sound speed",
                      "50",
                      Patterns::Double(0),
                      "Method = WCMPM only: the numerical sound speed c (m/s), "
                      "> 0, of the equation of state; it sets the explicit "
                      "time step h / c.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  NewtonianFluid<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    density           = prm.get_double("Density");
    viscosity         = prm.get_double("Viscosity");
    surface_tension   = prm.get_double("Surface tension coefficient");
    equation_of_state = prm.get("Equation of state") == "Tait" ?
                          EquationOfState::Tait :
                          EquationOfState::Morris;
    sound_speed       = prm.get_double("Sound speed");
    prm.leave_subsection();
    require_positive("Material/Density", density);
    require_positive("Material/Sound speed", sound_speed);
  }

  template <int dim>
  double
  NewtonianFluid<dim>::viscous_time_step(const double h) const
  {
    if (viscosity == 0)
      return std::numeric_limits<double>::infinity();
    return density * h * h / (2. * dim * viscosity);
  }

  template <int dim>
  double
  NewtonianFluid<dim>::capillary_time_step(const double h) const
  {
    if (surface_tension == 0)
      return std::numeric_limits<double>::infinity();
    // Brackbill et al. 1992 (seed 1 ref. 71) with the air's density 0: the
    // shortest capillary wave (wavelength 2 h) is resolved.
    return std::sqrt(density * h * h * h / (4 * M_PI * surface_tension));
  }

  template class NewtonianFluid<1>;
  template class NewtonianFluid<2>;
  template class NewtonianFluid<3>;
} // namespace impm
