#pragma once

#include <impm/materials/hyperelastic.h>

namespace impm
{
  /**
   * The compressible neo-Hookean solid of Bonet & Wood (2008, eq. 6.27-6.28,
   * 6.40), doc/solids_and_fsi.md:
   * psi = mu/2 (tr C - dim) - mu ln J + lambda/2 (ln J)^2,
   * sigma = mu/J (b - I) + lambda/J ln J I, with b = F F^T and J = det F.
   */
  template <int dim>
  class NeoHookean final : public Hyperelastic<dim>
  {
  public:
    std::string
    name() const override
    {
      return "neo-Hookean";
    }

    SymmetricTensor<2, dim>
    cauchy_stress(const Tensor<2, dim> &F) const override;

    double
    strain_energy_density(const Tensor<2, dim> &F) const override;

    /// (lambda + 2 mu - 2 lambda ln J) / J.
    double
    longitudinal_modulus(const Tensor<2, dim> &F,
                         const unsigned int    d) const override;
  };
} // namespace impm
