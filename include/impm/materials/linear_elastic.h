#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/symmetric_tensor.h>

#include <impm/materials/material_model.h>

namespace impm
{
  using namespace dealii;

  /**
   * Linear elastic material in the small-strain rate form the papers use
   * (seed 2 eq. 27): sigma^{n} = sigma^{n-1} + C : (strain rate) dt, with the
   * isotropic C of Young's modulus and Poisson's ratio (plane strain in 2D,
   * uniaxial stress in 1D).
   */
  template <int dim>
  class LinearElastic final : public MaterialModel<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);

    std::string
    name() const override
    {
      return "linear elastic";
    }

    /// Reads subsection Material; throws InputError for bad values.
    void
    parse_parameters(ParameterHandler &prm) override;

    double
    reference_density() const override
    {
      return density;
    }

    /// C : strain increment.
    SymmetricTensor<2, dim>
    stress_increment(const SymmetricTensor<2, dim> &strain_increment) const
    {
      if constexpr (dim == 1)
        return youngs_modulus * strain_increment;
      else
        return lambda * trace(strain_increment) * unit_symmetric_tensor<dim>() +
               2 * mu * strain_increment;
    }

    /**
     * sigma : eps / 2 with eps = C^-1 sigma = (sigma - lambda tr(sigma) /
     * (dim lambda + 2 mu) I) / (2 mu): the strain energy per volume of a
     * stress that the rate form (seed 2 eq. 27-28) built from zero, which
     * keeps sigma = C eps exactly.
     */
    double
    strain_energy_density(const SymmetricTensor<2, dim> &sigma) const
    {
      const double tr = trace(sigma);
      return (sigma * sigma - lambda * tr * tr / (dim * lambda + 2 * mu)) /
             (4 * mu);
    }

    /// V sigma : eps / 2, from the point's stress.
    double
    strain_energy(const ArrayView<const double> &properties) const override;

    /**
     * The modulus of the fastest (dilatational) wave, which sets the sound
     * speed of the critical time step: E in 1D (seed 2 eq. 45), lambda + 2 mu
     * in 2D/3D (equal to E for Poisson's ratio 0, the paper's cantilever).
     */
    double
    wave_modulus() const override
    {
      return lambda + 2 * mu;
    }

    double
    shear_modulus() const override
    {
      return mu;
    }

    double density        = 0;
    double youngs_modulus = 0;
    double poissons_ratio = 0;
    /// Lame parameters; in 1D lambda = 0 and 2 mu = E (uniaxial stress).
    double lambda = 0;
    double mu     = 0;
  };
} // namespace impm
