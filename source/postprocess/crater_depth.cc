#include <impm/core/exceptions.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

#include <optional>

namespace impm
{
  /// `crater depth` (`Axis`: x in 2D, x,z in 3D; `Initial surface
  /// height`): crater_depth = the height of the lowest crossing of the
  /// level set from fluid below to air above on the vertical impact axis,
  /// minus the initial pool surface height: negative while a crater is open
  /// (seed 1 section 7.3, Fig. 14), positive for a Worthington jet.
  template <int dim>
  class CraterDepthPostprocessor : public Postprocessor<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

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
    /// The axis; its cells are found once per grid.
    mutable std::optional<postprocess_tools::VerticalLine<dim>> axis;
    double surface_height = 0;
  };

  template <int dim>
  void
  CraterDepthPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Crater depth");
    prm.declare_entry("Axis",
                      "",
                      Patterns::Anything(),
                      "The vertical impact axis: 'x' (2D) or 'x,z' (3D).");
    prm.declare_entry("Initial surface height",
                      "0",
                      Patterns::Double(),
                      "The height y of the undisturbed pool surface (m).");
    prm.leave_subsection();
  }

  template <int dim>
  void
  CraterDepthPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    if constexpr (dim > 1)
      {
        prm.enter_subsection("Crater depth");
        const std::string text = prm.get("Axis");
        const auto        axes =
          parse_point_list<dim - 1>(text, "Postprocess/Crater depth/Axis");
        surface_height = prm.get_double("Initial surface height");
        prm.leave_subsection();
        if (axes.size() != 1)
          throw InputError("Postprocess/Crater depth/Axis = '" + text +
                           "' must be one position ('x' in 2D, 'x,z' in "
                           "3D).");
        axis.emplace(axes[0]);
      }
    else
      throw InputError("Postprocess/List of postprocessors: 'crater "
                       "depth' needs Dimension 2 or 3.");
  }

  template <int dim>
  void
  CraterDepthPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    postprocess_tools::require_cell_fields(s, "crater depth");
    axis->require_in_box(s, "Postprocess/Crater depth/Axis", 0);
  }

  template <int dim>
  std::vector<double>
  CraterDepthPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    // From the bottom up: the first fluid cell followed by air (the bottom
    // itself if the crater reaches it, the top if the column is full).
    const auto all    = axis->column(state);
    double     height = state.grid.lower_corner[1];
    if (!all.empty() && all[0].second < 0)
      {
        height = state.grid.upper_corner[1];
        for (unsigned int i = 0; i + 1 < all.size(); ++i)
          if (all[i + 1].second >= 0)
            {
              height = postprocess_tools::crossing(all, i);
              break;
            }
      }
    return {height - surface_height};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    CraterDepthPostprocessor,
    "crater depth",
    "crater_depth: the lowest fluid-to-air crossing of the level set on "
    "Crater depth/Axis minus the Initial surface height (seed 1 section "
    "7.3); iMPM or WCMPM, 2D or 3D.")
} // namespace impm
