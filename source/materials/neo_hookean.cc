#include <impm/materials/neo_hookean.h>

#include <cmath>

namespace impm
{
  template <int dim>
  SymmetricTensor<2, dim>
  NeoHookean<dim>::cauchy_stress(const Tensor<2, dim> &F) const
  {
    // Bonet & Wood eq. 6.28.
    const double            J = determinant(F);
    const auto             &c = this->constants;
    SymmetricTensor<2, dim> sigma =
      (c.mu / J) * (symmetrize(F * transpose(F)) - unit_symmetric_tensor<dim>());
    const double p = c.lambda / J * std::log(J);
    for (unsigned int a = 0; a < dim; ++a)
      sigma[a][a] += p;
    return sigma;
  }

  template <int dim>
  double
  NeoHookean<dim>::strain_energy_density(const Tensor<2, dim> &F) const
  {
    // Bonet & Wood eq. 6.27; in 2D plane strain tr C - 2 = tr C_3D - 3.
    const double log_J = std::log(determinant(F));
    const auto  &c     = this->constants;
    return 0.5 * c.mu * (scalar_product(F, F) - dim) - c.mu * log_J +
           0.5 * c.lambda * log_J * log_J;
  }

  template <int dim>
  double
  NeoHookean<dim>::longitudinal_modulus(const Tensor<2, dim> &F,
                                        const unsigned int) const
  {
    // Bonet & Wood eq. 6.40: c = lambda/J I x I + 2 (mu - lambda ln J)/J I.
    const double J = determinant(F);
    const auto  &c = this->constants;
    return (c.lambda + 2 * c.mu - 2 * c.lambda * std::log(J)) / J;
  }

  template class NeoHookean<1>;
  template class NeoHookean<2>;
  template class NeoHookean<3>;
} // namespace impm
