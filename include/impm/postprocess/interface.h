#pragma once

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/free_surface/level_set.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/materials/bodies.h>
#include <impm/particles/material_points.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// What a postprocessor may look at.
  template <int dim>
  struct SimulationState
  {
    const BackgroundGrid<dim> &grid;
    const MaterialPoints<dim> &points;
    double                     time;
    /// The bodies and their material models (the strain energy, 0 for a
    /// fluid).
    const Bodies<dim> *bodies = nullptr;
    /// Fluids only (nullptr otherwise): the cell table, the level set of
    /// the present particles and the cell pressure (owned and ghost cells).
    const CellTable<dim>      *cells     = nullptr;
    const LevelSet<dim>       *level_set = nullptr;
    const std::vector<double> *pressure  = nullptr;
    /// CG iterations of the last pressure solve and the last time step.
    double pressure_iterations = 0;
    double dt                  = 0;
    /// iMPM: |div v^{n+1}| / |div v*| over the interior fluid cells in
    /// the last step (IncompressibleMPM).
    double divergence_ratio = 0;
    /// The nodal masses of the last P2G (ghosted), or nullptr.
    const LinearAlgebra::distributed::Vector<double> *nodal_mass = nullptr;
    /// The nodal velocity of the last grid update, the boundary conditions
    /// applied (its ghost values not necessarily up to date), or nullptr.
    const LinearAlgebra::distributed::Vector<double> *nodal_velocity = nullptr;
  };

  /**
   * A postprocessor adds columns to statistics.csv (doc/output.md). Values
   * are collective: every rank calls values() and gets the same answer.
   *
   * Each postprocessor is a plugin: one source file under
   * source/postprocess/ that ends with IMPM_REGISTER_POSTPROCESSOR, which
   * makes its name selectable in Postprocess/List of postprocessors. Its
   * parameters, if any, live in its own subsection of Postprocess: the
   * class declares them in a static declare_parameters(ParameterHandler &)
   * and reads them in parse_parameters(ParameterHandler &); both are called
   * with the ParameterHandler in subsection Postprocess.
   */
  template <int dim>
  class Postprocessor
  {
  public:
    virtual ~Postprocessor() = default;

    /// Declares the parameters of the postprocessor (none here; a class
    /// that has some hides this one with its own).
    static void
    declare_parameters(ParameterHandler &)
    {}
    /// Reads them, once, when the postprocessor is selected; throws
    /// InputError for values that are not allowed.
    virtual void
    parse_parameters(ParameterHandler &)
    {}

    virtual std::vector<std::string>
    column_names() const = 0;
    /// Called once after the material points were seeded.
    virtual void
    initialize(const SimulationState<dim> &)
    {}
    virtual std::vector<double>
    values(const SimulationState<dim> &state) const = 0;
    /// What a resumed run needs of this postprocessor beyond initialize()
    /// (doc/checkpoint.md), as one line of text.
    virtual std::string
    save_state() const
    {
      return {};
    }
    virtual void
    load_state(const std::string &)
    {}
  };

  /// What the registry knows of one postprocessor.
  template <int dim>
  struct PostprocessorInfo
  {
    /// Its name in Postprocess/List of postprocessors.
    std::string name;
    /// One sentence: what its columns are.
    std::string description;
    /// Declares its parameters (the ParameterHandler in Postprocess).
    std::function<void(ParameterHandler &)> declare_parameters;
    /// A new one, parameters not yet read.
    std::function<std::unique_ptr<Postprocessor<dim>>()> create;
  };

  /// Adds a postprocessor to the registry of dimension @p dim (called by
  /// the static objects of IMPM_REGISTER_POSTPROCESSOR before main()).
  template <int dim>
  void
  register_postprocessor(
    const std::string                                          &name,
    const std::string                                          &description,
    const std::function<void(ParameterHandler &)>              &declare,
    const std::function<std::unique_ptr<Postprocessor<dim>>()> &create);

  /// Every registered postprocessor, in the listing order: the eleven of
  /// the first versions in the order the documentation and the pattern of
  /// List of postprocessors have always given them, then any other by name.
  /// The order never depends on the order in which the shared library's
  /// static objects ran (which follows the link order).
  template <int dim>
  std::vector<PostprocessorInfo<dim>>
  registered_postprocessors();

  namespace internal
  {
    /// The static object of IMPM_REGISTER_POSTPROCESSOR: registers
    /// Class<dim> when the library is loaded.
    template <int dim, template <int> class Class>
    struct PostprocessorRegistrar
    {
      PostprocessorRegistrar(const char *name, const char *description)
      {
        register_postprocessor<dim>(
          name,
          description,
          [](ParameterHandler &prm) { Class<dim>::declare_parameters(prm); },
          []() -> std::unique_ptr<Postprocessor<dim>> {
            return std::make_unique<Class<dim>>();
          });
      }
    };
  } // namespace internal
} // namespace impm

/**
 * Registers the class template @p classname (derived from
 * impm::Postprocessor<dim>, default constructible) under @p name for
 * dim = 1, 2 and 3, and instantiates it. Write it once, at the end of the
 * postprocessor's source file, inside namespace impm.
 */
#define IMPM_REGISTER_POSTPROCESSOR(classname, name, description)            \
  template class classname<1>;                                               \
  template class classname<2>;                                               \
  template class classname<3>;                                               \
  namespace IMPM_REGISTER_POSTPROCESSOR_##classname                          \
  {                                                                          \
    const ::impm::internal::PostprocessorRegistrar<1, classname> registrar_1d( \
      name,                                                                  \
      description);                                                          \
    const ::impm::internal::PostprocessorRegistrar<2, classname> registrar_2d( \
      name,                                                                  \
      description);                                                          \
    const ::impm::internal::PostprocessorRegistrar<3, classname> registrar_3d( \
      name,                                                                  \
      description);                                                          \
  }
