#pragma once

#include <deal.II/base/array_view.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/symmetric_tensor.h>

#include <memory>
#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * What a method needs to know of a body's material, whatever the model
   * (`Material/Model`): the density the points are seeded with, the modulus
   * of its fastest wave for the critical time step of seed 2, and the strain
   * energy the `energy` postprocessor reports. The stress update itself is
   * the model's own inline function (LinearElastic::stress_increment,
   * NewtonianFluid::pressure and deviatoric_stress), which the particle
   * loops of ExplicitMPM call without a virtual call per point: the engine
   * picks the model once per pass (doc/architecture.md, "Material models");
   * the finite-strain models (Hyperelastic) are one virtual call per point,
   * small beside their stress.
   */
  template <int dim>
  class MaterialModel
  {
  public:
    virtual ~MaterialModel() = default;

    /// The parameter value of `Material/Model` that selects this model.
    virtual std::string
    name() const = 0;

    /// Reads subsection Material; InputError for bad values.
    virtual void
    parse_parameters(ParameterHandler &prm) = 0;

    /// rho_0: the density of the points' initial state (kg/m^3).
    virtual double
    reference_density() const = 0;

    /**
     * M, the modulus of the fastest wave: the sound speed of the critical
     * time step is c^2 = M / rho_p (seed 2 eq. 45, 72-73).
     */
    virtual double
    wave_modulus() const = 0;

    /// The strain energy (J, per unit thickness in 2D) of a point with
    /// @p properties (ParticleProperties); 0 for a fluid, which stores none.
    virtual double
    strain_energy(const ArrayView<const double> &properties) const = 0;

    /// mu, the shear modulus of a solid (0 for a fluid): a solid in the
    /// incompressible fluid of iMPM carries its deviatoric stress only, and
    /// its shear wave sets the time step (doc/solids_and_fsi.md).
    virtual double
    shear_modulus() const
    {
      return 0;
    }

    /// Whether the points carry the deformation gradient
    /// (ParticleProperties::deformation_gradient): the finite-strain models.
    virtual bool
    needs_deformation_gradient() const
    {
      return false;
    }
  };

  /// Declares subsection Material: `Model` and the constants of every model.
  template <int dim>
  void
  declare_material_parameters(ParameterHandler &prm);

  /// The model `Material/Model` names, with its constants parsed.
  template <int dim>
  std::unique_ptr<MaterialModel<dim>>
  create_material_model(ParameterHandler &prm);
} // namespace impm
