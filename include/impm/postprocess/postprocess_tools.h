#pragma once

#include <deal.II/base/point.h>

#include <impm/postprocess/interface.h>

#include <string>
#include <utility>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// What several postprocessors share.
  namespace postprocess_tools
  {
    /// The axis names of the column names: x, y, z.
    extern const char *const axis_names[3];

    /// Parses 'x,y; x,y; ...' into points, naming @p parameter in errors.
    template <int dim>
    std::vector<Point<dim>>
    parse_point_list(const std::string &text, const std::string &parameter);

    /// InputError unless @p state has the free surface (Method = iMPM or
    /// WCMPM), which postprocessor @p name reads.
    template <int dim>
    void
    require_cell_fields(const SimulationState<dim> &state,
                        const std::string          &name);

    /// The cells on the vertical line through @p location (x in 2D, x,z in
    /// 3D), all ranks': (centre height, phi), from the bottom up.
    template <int dim>
    std::vector<std::pair<double, double>>
    vertical_column(const SimulationState<dim> &state,
                    const Point<dim - 1>       &location);

    /// The height where phi changes sign between entries i and i + 1 of a
    /// column (linear between the centres).
    inline double
    crossing(const std::vector<std::pair<double, double>> &column,
             const unsigned int                            i)
    {
      return column[i].first + (column[i + 1].first - column[i].first) *
                                 column[i].second /
                                 (column[i].second - column[i + 1].second);
    }
  } // namespace postprocess_tools

  using postprocess_tools::parse_point_list;
} // namespace impm
