#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>

#include <impm/postprocess/postprocessors.h>

#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// Postprocessors of the free-surface flow methods (INTERFACE.md).
  /// Those that read the cell fields need Method = iMPM or WCMPM.

  /// `front position`: the largest x of the material points within `Height`
  /// of the bottom (seed 1 section 7.1, the water-front toe l(T)).
  template <int dim>
  class FrontPositionPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit FrontPositionPostprocessor(const double height)
        : height(height)
    {}
    std::vector<std::string>
    column_names() const override
    {
      return {"front_position"};
    }
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    double height; // 0: one coarse cell
  };

  /// `pressure probes`: the cell pressure at each of `Points` (the cell
  /// that holds the point; 0 in air), columns pressure_<i>.
  template <int dim>
  class PressureProbesPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit PressureProbesPostprocessor(const std::vector<Point<dim>> &points)
        : probes(points)
    {}
    std::vector<std::string>
    column_names() const override;
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    std::vector<Point<dim>> probes;
  };

  /// `surface height`: on the vertical line through each of `Locations` (x
  /// in 2D, x,z in 3D), the height of the highest crossing of the level set
  /// from fluid below to air above, linear between the cell centres.
  template <int dim>
  class SurfaceHeightPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit SurfaceHeightPostprocessor(
      const std::vector<Point<dim - 1>> &locations)
        : locations(locations)
    {}
    std::vector<std::string>
    column_names() const override;
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    std::vector<Point<dim - 1>> locations;
  };

  /// `crater depth` (`Axis`: x in 2D, x,z in 3D; `Initial surface
  /// height`): crater_depth = the height of the lowest crossing of the
  /// level set from fluid below to air above on the vertical impact axis,
  /// minus the initial pool surface height: negative while a crater is open
  /// (seed 1 section 7.3, Fig. 14), positive for a Worthington jet.
  template <int dim>
  class CraterDepthPostprocessor : public Postprocessor<dim>
  {
  public:
    CraterDepthPostprocessor(const Point<dim - 1> &axis,
                             const double          surface_height)
        : axis(axis)
        , surface_height(surface_height)
    {}
    std::vector<std::string>
    column_names() const override
    {
      return {"crater_depth"};
    }
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    Point<dim - 1> axis;
    double         surface_height;
  };

  /// `pressure statistics` (`Reference pressure` p_ref, e.g. the Laplace
  /// pressure of a drop): over the N_d fluid cells, pressure_mean = p* =
  /// mean p / p_ref and pressure_L2_rel = (sum (p - p_ref)^2 / (N_d
  /// p_ref^2))^(1/2) (seed 1 eq. 56).
  template <int dim>
  class PressureStatisticsPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit PressureStatisticsPostprocessor(const double reference)
        : reference(reference)
    {}
    std::vector<std::string>
    column_names() const override
    {
      return {"pressure_mean", "pressure_L2_rel"};
    }
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    double reference;
  };

  /// `pressure error`: pressure_error = max over the fluid cells that have
  /// no air neighbour of |p - p*| / |p*|, p* the `Exact pressure` function
  /// of x and t at the cell centre (cells where p* = 0 are skipped).
  template <int dim>
  class PressureErrorPostprocessor : public Postprocessor<dim>
  {
  public:
    explicit PressureErrorPostprocessor(ParameterHandler &prm);
    std::vector<std::string>
    column_names() const override
    {
      return {"pressure_error"};
    }
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    mutable Functions::ParsedFunction<dim> exact_pressure;
  };

  /// `fluid statistics`: total_mass (sum of the point masses), max_speed
  /// (largest point speed) and fluid_cells (cells with phi < 0).
  template <int dim>
  class FluidStatisticsPostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override
    {
      return {"total_mass", "max_speed", "fluid_cells"};
    }
    std::vector<double>
    values(const SimulationState<dim> &state) const override;
  };

  /// `solver`: pressure_iterations (CG, last solve), critical_dt (the last
  /// step's dt), min_nodal_mass (smallest positive nodal mass) and, iMPM,
  /// divergence_ratio (|div v^{n+1}| / |div v*| in the interior, last step).
  template <int dim>
  class SolverPostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override
    {
      return {"pressure_iterations",
              "critical_dt",
              "min_nodal_mass",
              "divergence_ratio"};
    }
    std::vector<double>
    values(const SimulationState<dim> &state) const override;
  };

  /// Declares the subsections of these postprocessors in Postprocess.
  template <int dim>
  void
  declare_fluid_postprocessor_parameters(ParameterHandler &prm);

  /// The postprocessor called @p name, or nullptr if it is not one of
  /// these; @p prm is in subsection Postprocess.
  template <int dim>
  std::unique_ptr<Postprocessor<dim>>
  create_fluid_postprocessor(const std::string &name, ParameterHandler &prm);
} // namespace impm
