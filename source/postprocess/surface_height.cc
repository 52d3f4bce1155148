#include <impm/core/exceptions.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

namespace impm
{
  /// `surface height`: on the vertical line through each of `Locations` (x
  /// in 2D, x,z in 3D), the height of the highest crossing of the level set
  /// from fluid below to air above, linear between the cell centres. Needs
  /// the free surface of Method = iMPM or WCMPM, and Dimension 2 or 3.
  template <int dim>
  class SurfaceHeightPostprocessor : public Postprocessor<dim>
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

    std::vector<std::string>
    column_names() const override;
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    /// One per location; their cells are found once per grid.
    mutable std::vector<postprocess_tools::VerticalLine<dim>> lines;
  };

  template <int dim>
  void
  SurfaceHeightPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Surface height");
    prm.declare_entry("Locations",
                      "",
                      Patterns::Anything(),
                      "Horizontal positions 'x; x; ...' (2D) or 'x,z; ...' "
                      "(3D); columns surface_height_<i>.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  SurfaceHeightPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    if constexpr (dim > 1)
      {
        prm.enter_subsection("Surface height");
        const auto locations =
          parse_point_list<dim - 1>(prm.get("Locations"),
                                    "Postprocess/Surface height/Locations");
        prm.leave_subsection();
        lines.clear();
        for (const auto &location : locations)
          lines.emplace_back(location);
        if (locations.empty())
          throw InputError("Postprocess/List of postprocessors names "
                           "'surface height' but Postprocess/Surface "
                           "height/Locations is empty.");
      }
    else
      throw InputError("Postprocess/List of postprocessors: 'surface "
                       "height' needs Dimension 2 or 3.");
  }

  template <int dim>
  std::vector<std::string>
  SurfaceHeightPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (unsigned int i = 0; i < lines.size(); ++i)
      names.push_back("surface_height_" + std::to_string(i));
    return names;
  }

  template <int dim>
  void
  SurfaceHeightPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    postprocess_tools::require_cell_fields(s, "surface height");
    for (unsigned int i = 0; i < lines.size(); ++i)
      lines[i].require_in_box(s, "Postprocess/Surface height/Locations", i);
  }

  template <int dim>
  std::vector<double>
  SurfaceHeightPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    std::vector<double> heights;
    for (auto &line : lines)
      {
        const auto all    = line.column(state);
        double     height = state.grid.lower_corner[1];
        for (unsigned int i = all.size(); i-- > 0;)
          if (all[i].second < 0)
            {
              if (i + 1 == all.size())
                height = state.grid.upper_corner[1];
              else
                height = postprocess_tools::crossing(all, i);
              break;
            }
        heights.push_back(height);
      }
    return heights;
  }

  IMPM_REGISTER_POSTPROCESSOR(
    SurfaceHeightPostprocessor,
    "surface height",
    "surface_height_<i>: the height of the highest fluid-to-air crossing of "
    "the level set on the vertical line through each of Surface "
    "height/Locations; iMPM or WCMPM, 2D or 3D.")
} // namespace impm
