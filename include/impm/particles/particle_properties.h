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
    /// The properties every point has.
    static constexpr unsigned int n_properties = material_id + 1;
    /**
     * The deformation gradient F (row-major, F[i][j] at i dim + j), which
     * only the points of a finite-strain model carry
     * (MaterialModel::needs_deformation_gradient): the handler then holds
     * n_properties + n_deformation_gradient_components properties per point
     * (MaterialPoints::n_properties_per_point) and the others pay nothing.
     */
    static constexpr unsigned int deformation_gradient = n_properties;
    static constexpr unsigned int n_deformation_gradient_components =
      dim * dim;
    /// The most properties a point can have.
    static constexpr unsigned int max_n_properties =
      n_properties + n_deformation_gradient_components;
  };

  /// Read the deformation gradient stored from @p first on.
  template <int dim>
  inline dealii::Tensor<2, dim>
  read_deformation_gradient(const double *first)
  {
    dealii::Tensor<2, dim> F;
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        F[i][j] = first[i * dim + j];
    return F;
  }

  /// Store a deformation gradient from @p first on.
  template <int dim>
  inline void
  write_deformation_gradient(const dealii::Tensor<2, dim> &F, double *first)
  {
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        first[i * dim + j] = F[i][j];
  }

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
