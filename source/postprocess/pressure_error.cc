#include <deal.II/base/mpi.h>
#include <deal.II/base/parsed_function.h>

#include <impm/core/collective_check.h>
#include <impm/core/parameter_tools.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace impm
{
  /// `pressure error`: pressure_error = max over the fluid cells that have
  /// no air neighbour of |p - p*| / |p*|, p* the `Exact pressure` function
  /// of x and t at the cell centre (cells where p* = 0 are skipped).
  template <int dim>
  class PressureErrorPostprocessor : public Postprocessor<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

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
    std::string                            expression;
  };

  template <int dim>
  void
  PressureErrorPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure error");
    prm.enter_subsection("Exact pressure");
    Functions::ParsedFunction<dim>::declare_parameters(prm, 1);
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressureErrorPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure error");
    prm.enter_subsection("Exact pressure");
    expression = parse_function(exact_pressure,
                                prm,
                                "Postprocess/Pressure error/Exact pressure");
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressureErrorPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    postprocess_tools::require_cell_fields(s, "pressure error");
    // A p* that is not a number anywhere in the box is bad input; one that
    // becomes so later makes pressure_error nan (values()).
    exact_pressure.set_time(s.time);
    collective_check<InputError>(s.grid.communicator, [&]() {
      for (const unsigned int c : s.cells->owned_cells)
        require_finite_value("Postprocess/Pressure error/Exact pressure",
                             expression,
                             s.cells->centres[c],
                             exact_pressure.value(s.cells->centres[c]));
    });
  }

  template <int dim>
  std::vector<double>
  PressureErrorPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    exact_pressure.set_time(state.time);
    const auto &table = *state.cells;
    double      error = 0;
    bool        undefined = false; // p* not finite in a fluid cell
    for (const unsigned int c : table.owned_cells)
      {
        if (!state.level_set->interior_fluid(table, c))
          continue;
        const double exact = exact_pressure.value(table.centres[c]);
        undefined = undefined || !std::isfinite(exact);
        if (exact != 0)
          error = std::max(error,
                           std::abs((*state.pressure)[c] - exact) /
                             std::abs(exact));
      }
    if (Utilities::MPI::logical_or(undefined, state.grid.communicator))
      return {std::numeric_limits<double>::quiet_NaN()};
    return {Utilities::MPI::max(error, state.grid.communicator)};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    PressureErrorPostprocessor,
    "pressure error",
    "pressure_error: the largest relative deviation of the cell pressure "
    "from Pressure error/Exact pressure over the fluid cells without an air "
    "neighbour; iMPM or WCMPM.")
} // namespace impm
