#pragma once

#include <impm/materials/hyperelastic.h>

namespace impm
{
  /**
   * The St. Venant-Kirchhoff solid (Bonet & Wood 2008, eq. 6.18-6.19),
   * doc/solids_and_fsi.md: the linear elastic law between the Green-Lagrange
   * strain E = (C - I)/2 and the second Piola-Kirchhoff stress,
   * S = lambda tr(E) I + 2 mu E, psi = lambda/2 tr(E)^2 + mu E:E, and
   * sigma = F S F^T / J = (lambda tr(E) b + mu (b^2 - b)) / J. It is the
   * model of Turek & Hron's CSM tests; it softens under strong compression.
   */
  template <int dim>
  class StVenantKirchhoff final : public Hyperelastic<dim>
  {
  public:
    std::string
    name() const override
    {
      return "St. Venant-Kirchhoff";
    }

    SymmetricTensor<2, dim>
    cauchy_stress(const Tensor<2, dim> &F) const override;

    double
    strain_energy_density(const Tensor<2, dim> &F) const override;

    /// (lambda + 2 mu) b_dd^2 / J.
    double
    longitudinal_modulus(const Tensor<2, dim> &F,
                         const unsigned int    d) const override;
  };
} // namespace impm
