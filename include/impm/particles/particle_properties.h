#pragma once

#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

namespace impm
{
  /**
   * The one place that names the layout of the material point properties in
   * the ParticleHandler. Every other file uses these indices; no magic
   * offsets elsewhere.
   *
   * Tensors are stored as their unrolled components in deal.II's
   * SymmetricTensor order (diagonal first, then xy, xz, yz).
   */
  template <int dim>
  struct ParticleProperties
  {
    static constexpr unsigned int n_tensor_components = dim * (dim + 1) / 2;

    static constexpr unsigned int mass     = 0;
    static constexpr unsigned int volume   = 1;
    static constexpr unsigned int velocity = 2;
    /// The strain is not stored: for the linear elastic model it is
    /// C^-1 sigma (LinearElastic::strain_energy_density), and the fluids do
    /// not need it.
    static constexpr unsigned int stress = velocity + dim;
    static constexpr unsigned int initial_position =
      stress + n_tensor_components;
    static constexpr unsigned int material_id  = initial_position + dim;
    static constexpr unsigned int n_properties = material_id + 1;
  };

  /// Read a symmetric tensor stored from @p first on.
  template <int dim>
  inline dealii::SymmetricTensor<2, dim>
  read_symmetric_tensor(const double *first)
  {
    dealii::SymmetricTensor<2, dim> t;
    for (unsigned int i = 0; i < t.n_independent_components; ++i)
      t[t.unrolled_to_component_indices(i)] = first[i];
    return t;
  }

  /// Store a symmetric tensor from @p first on.
  template <int dim>
  inline void
  write_symmetric_tensor(const dealii::SymmetricTensor<2, dim> &t,
                         double                                *first)
  {
    for (unsigned int i = 0; i < t.n_independent_components; ++i)
      first[i] = t[t.unrolled_to_component_indices(i)];
  }
} // namespace impm
