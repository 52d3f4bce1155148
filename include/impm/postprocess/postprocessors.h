#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/point.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/free_surface/level_set.h>
#include <impm/materials/linear_elastic.h>
#include <impm/particles/material_points.h>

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
    /// The elastic law of an explicit (solid) run, whose compliance gives
    /// the strain energy; nullptr for the fluids, which have none.
    const LinearElastic<dim> *material = nullptr;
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
  };

  /**
   * A postprocessor adds columns to statistics.csv (INTERFACE.md). Values are
   * collective: every rank calls values() and gets the same answer.
   */
  template <int dim>
  class Postprocessor
  {
  public:
    virtual ~Postprocessor() = default;
    virtual std::vector<std::string>
    column_names() const = 0;
    /// Called once after the material points were seeded.
    virtual void
    initialize(const SimulationState<dim> &)
    {}
    virtual std::vector<double>
    values(const SimulationState<dim> &state) const = 0;
    /// What a resumed run needs of this postprocessor beyond initialize()
    /// (Checkpoint), as one line of text.
    virtual std::string
    save_state() const
    {
      return {};
    }
    virtual void
    load_state(const std::string &)
    {}
  };

  /**
   * `energy`: kinetic energy sum m v^2 / 2, strain energy sum V sigma:eps / 2
   * (exact for the linear elastic small-strain model) and the total momentum.
   */
  template <int dim>
  class EnergyPostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;
  };

  /**
   * `point displacement`: displacement of the material point whose initial
   * position is nearest each of `Points`.
   */
  template <int dim>
  class PointDisplacementPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit PointDisplacementPostprocessor(
      const std::vector<Point<dim>> &points);
    std::vector<std::string>
    column_names() const override;
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;
    /// The tracked ids: the nearest point may have left meanwhile.
    std::string
    save_state() const override;
    void
    load_state(const std::string &text) override;

  private:
    std::vector<Point<dim>>            requested;
    std::vector<types::particle_index> tracked_ids;
  };

  /**
   * `error norm`: e = sum_p |u_p - u*_p|^2 V_p (seed 2 eq. 81), u_p the
   * point's displacement and u*_p the `Exact displacement` function (dim
   * components of x and t) at the point's initial position (the material
   * coordinate, which the paper's small-deformation solutions use).
   */
  template <int dim>
  class ErrorNormPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit ErrorNormPostprocessor(ParameterHandler &prm);

    std::vector<std::string>
    column_names() const override;

    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    mutable Functions::ParsedFunction<dim> exact_displacement;
  };

  /// Owns subsection Postprocess and the selected postprocessors.
  template <int dim>
  class Postprocessors
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm);

    void
    initialize(const SimulationState<dim> &state);
    std::vector<std::string>
    column_names() const;
    std::vector<double>
    values(const SimulationState<dim> &state) const;
    /// Postprocessor::save_state() of each (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    double      output_interval = 0;
    std::string output_format   = "vtu";

  private:
    std::vector<std::unique_ptr<Postprocessor<dim>>> postprocessors;
  };

  /// Parses 'x,y; x,y; ...' into points, naming @p parameter in errors.
  template <int dim>
  std::vector<Point<dim>>
  parse_point_list(const std::string &text, const std::string &parameter);
} // namespace impm
