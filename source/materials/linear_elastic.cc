#include <impm/core/exceptions.h>
#include <impm/materials/linear_elastic.h>
#include <impm/core/parameter_tools.h>
#include <impm/particles/particle_properties.h>

namespace impm
{
  template <int dim>
  void
  LinearElastic<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    prm.declare_entry("Density",
                      "1000",
                      Patterns::Double(0),
                      "Mass density (kg/m^3), > 0.");
    prm.declare_entry("Young's modulus",
                      "1e6",
                      Patterns::Double(0),
                      "Young's modulus E (Pa), > 0.");
    prm.declare_entry("Poisson's ratio",
                      "0",
                      Patterns::Double(-1, 0.5),
                      "Poisson's ratio, in (-1, 0.5). Not used in 1D.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  LinearElastic<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    density        = prm.get_double("Density");
    youngs_modulus = prm.get_double("Young's modulus");
    poissons_ratio = prm.get_double("Poisson's ratio");
    prm.leave_subsection();
    require_positive("Material/Density", density);
    require_positive("Material/Young's modulus", youngs_modulus);
    if (!(poissons_ratio > -1 && poissons_ratio < 0.5))
      throw InputError(
        "Material/Poisson's ratio = " + Utilities::to_string(poissons_ratio) +
        " is not allowed: it must lie in (-1, 0.5).");
    // 1D is a bar in uniaxial stress, sigma = E epsilon (seed 2 eq. 15);
    // 2D is plane strain.
    lambda = dim == 1 ? 0.
                      : youngs_modulus * poissons_ratio /
                          ((1 + poissons_ratio) * (1 - 2 * poissons_ratio));
    mu     = dim == 1 ? youngs_modulus / 2
                      : youngs_modulus / (2 * (1 + poissons_ratio));
  }

  template <int dim>
  double
  LinearElastic<dim>::strain_energy(
    const ArrayView<const double> &properties) const
  {
    using Props = ParticleProperties<dim>;
    return properties[Props::volume] *
           strain_energy_density(
             read_symmetric_tensor<dim>(&properties[Props::stress]));
  }

  template class LinearElastic<1>;
  template class LinearElastic<2>;
  template class LinearElastic<3>;
} // namespace impm
