#include <deal.II/base/mpi.h>

#include <impm/particles/particle_properties.h>
#include <impm/postprocess/interface.h>

#include <algorithm>
#include <cmath>

namespace impm
{
  /// `fluid statistics`: total_mass (sum of the point masses), max_speed
  /// (largest point speed) and fluid_cells (cells with phi < 0; 0 without
  /// a free surface).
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

  template <int dim>
  std::vector<double>
  FluidStatisticsPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    using Props = ParticleProperties<dim>;
    double mass = 0, speed2 = 0, n_fluid = 0;
    for (const auto &particle : state.points.handler)
      {
        const auto props = particle.get_properties();
        mass += props[Props::mass];
        double s = 0;
        for (unsigned int d = 0; d < dim; ++d)
          s += props[Props::velocity + d] * props[Props::velocity + d];
        speed2 = std::max(speed2, s);
      }
    if (state.level_set != nullptr)
      for (const unsigned int c : state.level_set->owned_region)
        n_fluid += state.level_set->type[c] == CellType::fluid;
    const MPI_Comm comm = state.grid.communicator;
    return {Utilities::MPI::sum(mass, comm),
            std::sqrt(Utilities::MPI::max(speed2, comm)),
            Utilities::MPI::sum(n_fluid, comm)};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    FluidStatisticsPostprocessor,
    "fluid statistics",
    "total_mass, max_speed and fluid_cells: the sum of the point masses, the "
    "largest point speed and the number of fluid cells.")
} // namespace impm
