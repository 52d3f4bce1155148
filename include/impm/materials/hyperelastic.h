#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

#include <impm/materials/linear_elastic.h>
#include <impm/materials/material_model.h>

namespace impm
{
  using namespace dealii;

  /**
   * An isotropic hyperelastic solid at finite strain (doc/solids_and_fsi.md):
   * the points carry the deformation gradient F, updated by
   * F <- (I + dt grad v) F, and the Cauchy stress is a function of F alone,
   * so a rigid rotation stresses nothing. The constants are those of the
   * linear elastic model (Density, Young's modulus, Poisson's ratio; plane
   * strain in 2D, lambda = 0 and 2 mu = E in 1D), to which every model
   * reduces at small strain. The derived models give the stress, the strain
   * energy and the longitudinal modulus of the current state.
   */
  template <int dim>
  class Hyperelastic : public MaterialModel<dim>
  {
  public:
    /// Reads subsection Material; throws InputError for bad values.
    void
    parse_parameters(ParameterHandler &prm) override;

    double
    reference_density() const override
    {
      return constants.density;
    }

    /// lambda + 2 mu: the longitudinal modulus of the undeformed state.
    double
    wave_modulus() const override
    {
      return constants.wave_modulus();
    }

    double
    shear_modulus() const override
    {
      return constants.mu;
    }

    bool
    needs_deformation_gradient() const override
    {
      return true;
    }

    /// V_0 psi(F) with V_0 = m / rho_0.
    double
    strain_energy(const ArrayView<const double> &properties) const override;

    /// sigma(F), the Cauchy stress.
    virtual SymmetricTensor<2, dim>
    cauchy_stress(const Tensor<2, dim> &F) const = 0;

    /// psi(F), the strain energy per reference volume.
    virtual double
    strain_energy_density(const Tensor<2, dim> &F) const = 0;

    /**
     * c_dddd(F), the spatial tangent modulus of a longitudinal wave along
     * axis @p d: with the stress sigma_dd it is rho c^2 of the current
     * state, which the critical time step uses in place of the constant
     * modulus of the linear elastic model (seed 2 eq. 45, 73).
     */
    virtual double
    longitudinal_modulus(const Tensor<2, dim> &F, const unsigned int d) const = 0;

    /**
     * F of the step's end from F of its start and the velocity gradient L
     * (dv_a/dx_b at [a][b]): the midpoint rule of Hughes & Winget (1980),
     * F <- (I - dt L/2)^-1 (I + dt L/2) F, second order where the forward
     * F <- (I + dt L) F is first, and exact for a rigid rotation (a skew L
     * gives an orthogonal factor), so a spinning body gains no stretch
     * however many steps it turns (doc/solids_and_fsi.md).
     */
    static Tensor<2, dim>
    updated_deformation_gradient(const Tensor<2, dim> &F,
                                 const Tensor<2, dim> &L,
                                 const double          dt)
    {
      const Tensor<2, dim> identity  = unit_symmetric_tensor<dim>();
      const Tensor<2, dim> half_step = (0.5 * dt) * L;
      return invert(identity - half_step) * (F + half_step * F);
    }

    /// The constants (and the small-strain limit).
    LinearElastic<dim> constants;
  };
} // namespace impm
