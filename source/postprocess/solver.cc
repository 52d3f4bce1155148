#include <deal.II/base/mpi.h>

#include <impm/postprocess/interface.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace impm
{
  /// `solver`: pressure_iterations (CG, last solve), critical_dt (the last
  /// step's dt), min_nodal_mass (smallest positive nodal mass) and, iMPM,
  /// divergence_ratio (|div v^{n+1}| / |div v*| in the interior, last step;
  /// doc/incompressible_mpm.md).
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

  template <int dim>
  std::vector<double>
  SolverPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    double m_min = std::numeric_limits<double>::infinity();
    if (state.nodal_mass != nullptr)
      for (unsigned int k = 0; k < state.nodal_mass->locally_owned_size(); ++k)
        if (state.nodal_mass->local_element(k) > 0)
          m_min = std::min(m_min, state.nodal_mass->local_element(k));
    m_min = Utilities::MPI::min(m_min, state.grid.communicator);
    return {state.pressure_iterations,
            state.dt,
            std::isfinite(m_min) ? m_min : 0.,
            state.divergence_ratio};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    SolverPostprocessor,
    "solver",
    "pressure_iterations, critical_dt, min_nodal_mass and divergence_ratio: "
    "the last pressure solve's CG iterations, the last step, the smallest "
    "positive nodal mass and the iMPM divergence ratio.")
} // namespace impm
