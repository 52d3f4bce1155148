#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/materials/material_model.h>
#include <impm/particles/particle_properties.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The bodies of a scene and their material models (doc/parameters.md,
   * "Bodies"; doc/solids_and_fsi.md). `Bodies/Number of bodies = 0` (the
   * default) is the one body of `subsection Material` and `subsection
   * Material points`, as every scene before the bodies; N >= 1 are the
   * bodies of `subsection Bodies/Body 0` ... `Body N-1`, each with its own
   * `Material` and `Material points` (Region, Initial velocity, Particle
   * file). A point's material id is its body's number.
   */
  template <int dim>
  class Bodies
  {
  public:
    /// The most bodies a scene can have (the subsections declared).
    static constexpr unsigned int max_n_bodies = 8;

    /// Declares Bodies/Number of bodies and each Body k/Material.
    static void
    declare_parameters(ParameterHandler &prm);

    /// Bodies/Number of bodies as set; 0 means the one body of Material.
    static unsigned int
    n_bodies_set(ParameterHandler &prm);

    /// The subsections that hold body @p k's parameters when there are
    /// @p n_set bodies (n_bodies_set): {} for the one body of the top
    /// level, {"Bodies", "Body k"} otherwise.
    static std::vector<std::string>
    subsection_path(const unsigned int n_set, const unsigned int k);

    /// "Material" or "Bodies/Body k/Material", for messages.
    static std::string
    parameter_prefix(const unsigned int n_set, const unsigned int k);

    /// Creates each body's model (create_material_model in its
    /// subsection); InputError for bad values.
    void
    parse_parameters(ParameterHandler &prm);

    unsigned int
    size() const
    {
      return models.size();
    }

    const MaterialModel<dim> &
    operator[](const unsigned int body) const
    {
      return *models[body];
    }

    /// The body a point with @p properties belongs to.
    static unsigned int
    body_of(const double *properties)
    {
      return static_cast<unsigned int>(
        std::lround(properties[ParticleProperties<dim>::material_id]));
    }

    /// Each body's reference density, by body.
    std::vector<double>
    reference_densities() const
    {
      std::vector<double> densities;
      for (const auto &model : models)
        densities.push_back(model->reference_density());
      return densities;
    }

    /// Whether the points carry F: some body has a finite-strain model.
    bool
    needs_deformation_gradient() const;

    /// Every body has @p name as its model.
    bool
    all_are(const std::string &name) const;

  private:
    std::vector<std::unique_ptr<MaterialModel<dim>>> models;
  };
} // namespace impm
