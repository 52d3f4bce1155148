#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

#include <cmath>
#include <limits>

namespace impm
{
  /// `pressure statistics` (`Reference pressure` p_ref, e.g. the Laplace
  /// pressure of a drop): over the N_d fluid cells, pressure_mean = p* =
  /// mean p / p_ref and pressure_L2_rel = (sum (p - p_ref)^2 / (N_d
  /// p_ref^2))^(1/2) (seed 1 eq. 56).
  template <int dim>
  class PressureStatisticsPostprocessor : public Postprocessor<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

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
    double reference = 0;
  };

  template <int dim>
  void
  PressureStatisticsPostprocessor<dim>::declare_parameters(
    ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure statistics");
    prm.declare_entry("Reference pressure",
                      "0",
                      Patterns::Double(),
                      "p_ref of seed 1 eq. 56 (Pa), not 0: e.g. the Laplace "
                      "pressure gamma / R (2D) or 2 gamma / R (3D) of a "
                      "drop.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressureStatisticsPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure statistics");
    reference              = prm.get_double("Reference pressure");
    const std::string text = prm.get("Reference pressure");
    prm.leave_subsection();
    if (reference == 0)
      throw InputError("Postprocess/Pressure statistics/Reference "
                       "pressure = " +
                       text +
                       " is not allowed: p* and L2 divide by it (give "
                       "the expected pressure, not 0).");
  }

  template <int dim>
  void
  PressureStatisticsPostprocessor<dim>::initialize(
    const SimulationState<dim> &s)
  {
    postprocess_tools::require_cell_fields(s, "pressure statistics");
  }

  template <int dim>
  std::vector<double>
  PressureStatisticsPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    // Seed 1 eq. 56, summed in units of p_ref: a p_ref near the largest
    // double squares to no overflow.
    double sum = 0, sum2 = 0, n = 0;
    for (const unsigned int c : state.cells->owned_cells)
      if (state.level_set->type[c] == CellType::fluid)
        {
          const double p = (*state.pressure)[c];
          sum += p / reference;
          sum2 += Utilities::fixed_power<2>((p - reference) / reference);
          ++n;
        }
    const MPI_Comm comm = state.grid.communicator;
    sum                 = Utilities::MPI::sum(sum, comm);
    sum2                = Utilities::MPI::sum(sum2, comm);
    n                   = Utilities::MPI::sum(n, comm);
    // No fluid cell: both are undefined (doc/output.md).
    if (n == 0)
      return {std::numeric_limits<double>::quiet_NaN(),
              std::numeric_limits<double>::quiet_NaN()};
    return {sum / n, std::sqrt(sum2 / n)};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    PressureStatisticsPostprocessor,
    "pressure statistics",
    "pressure_mean and pressure_L2_rel: the mean fluid-cell pressure and the "
    "relative L2 deviation from Pressure statistics/Reference pressure (seed "
    "1 eq. 56); iMPM or WCMPM.")
} // namespace impm
