#include <impm/materials/st_venant_kirchhoff.h>

namespace impm
{
  template <int dim>
  SymmetricTensor<2, dim>
  StVenantKirchhoff<dim>::cauchy_stress(const Tensor<2, dim> &F) const
  {
    // sigma = F S F^T / J with S = lambda tr(E) I + 2 mu E, E = (C - I)/2.
    const SymmetricTensor<2, dim> E =
      0.5 * (symmetrize(transpose(F) * F) - unit_symmetric_tensor<dim>());
    const auto                   &c = this->constants;
    const SymmetricTensor<2, dim> S =
      c.lambda * trace(E) * unit_symmetric_tensor<dim>() + 2 * c.mu * E;
    return symmetrize(F * Tensor<2, dim>(S) * transpose(F)) / determinant(F);
  }

  template <int dim>
  double
  StVenantKirchhoff<dim>::strain_energy_density(const Tensor<2, dim> &F) const
  {
    const SymmetricTensor<2, dim> E =
      0.5 * (symmetrize(transpose(F) * F) - unit_symmetric_tensor<dim>());
    const auto  &c  = this->constants;
    const double tr = trace(E);
    return 0.5 * c.lambda * tr * tr + c.mu * (E * E);
  }

  template <int dim>
  double
  StVenantKirchhoff<dim>::longitudinal_modulus(const Tensor<2, dim> &F,
                                               const unsigned int    d) const
  {
    // The push-forward of the constant material tangent:
    // c_dddd = F_dI F_dJ F_dK F_dL C_IJKL / J = (lambda + 2 mu) b_dd^2 / J.
    double b_dd = 0;
    for (unsigned int i = 0; i < dim; ++i)
      b_dd += F[d][i] * F[d][i];
    const auto &c = this->constants;
    return (c.lambda + 2 * c.mu) * b_dd * b_dd / determinant(F);
  }

  template class StVenantKirchhoff<1>;
  template class StVenantKirchhoff<2>;
  template class StVenantKirchhoff<3>;
} // namespace impm
