#include <impm/materials/hyperelastic.h>
#include <impm/particles/particle_properties.h>

namespace impm
{
  template <int dim>
  void
  Hyperelastic<dim>::parse_parameters(ParameterHandler &prm)
  {
    constants.parse_parameters(prm);
  }

  template <int dim>
  double
  Hyperelastic<dim>::strain_energy(
    const ArrayView<const double> &properties) const
  {
    using Props = ParticleProperties<dim>;
    return properties[Props::mass] / constants.density *
           strain_energy_density(read_deformation_gradient<dim>(
             &properties[Props::deformation_gradient]));
  }

  template class Hyperelastic<1>;
  template class Hyperelastic<2>;
  template class Hyperelastic<3>;
} // namespace impm
