#include <deal.II/base/mpi.h>

#include <impm/postprocess/interface.h>

#include <algorithm>
#include <limits>

namespace impm
{
  /// `front position`: the largest x of the material points within `Height`
  /// of the bottom (seed 1 section 7.1, the water-front toe l(T)).
  template <int dim>
  class FrontPositionPostprocessor : public Postprocessor<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

    std::vector<std::string>
    column_names() const override
    {
      return {"front_position"};
    }
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    double height = 0; // 0: one coarse cell
  };

  template <int dim>
  void
  FrontPositionPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Front position");
    prm.declare_entry("Height",
                      "0",
                      Patterns::Double(0),
                      "Points lower than this above the bottom count for the "
                      "front (m); 0 means one coarse cell.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  FrontPositionPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Front position");
    height = prm.get_double("Height");
    prm.leave_subsection();
  }

  template <int dim>
  std::vector<double>
  FrontPositionPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    const double h = height > 0 ? height : state.grid.cell_size;
    const double bottom = state.grid.lower_corner[dim > 1 ? 1 : 0];
    double       front  = -std::numeric_limits<double>::infinity();
    for (const auto &particle : state.points.handler)
      if (particle.get_location()[dim > 1 ? 1 : 0] - bottom < h)
        front = std::max(front, particle.get_location()[0]);
    // No point near the bottom leaves -inf, which statistics.csv writes as
    // nan (undefined, doc/output.md).
    return {Utilities::MPI::max(front, state.grid.communicator)};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    FrontPositionPostprocessor,
    "front position",
    "front_position: the largest x of the material points within Front "
    "position/Height of the bottom (seed 1 section 7.1); nan while no point "
    "is that low.")
} // namespace impm
