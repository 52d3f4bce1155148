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

    /// The vertical line through a location (x in 2D, x,z in 3D). Its
    /// owned cells are found once per grid (CellTable::generation), so that
    /// reading a column costs the column's cells, not the grid's
    /// (doc/performance.md, cost follows the fluid).
    template <int dim>
    class VerticalLine
    {
    public:
      explicit VerticalLine(const Point<dim - 1> &location)
          : location(location)
      {}

      /// InputError naming @p parameter and the location's @p index unless
      /// the line lies in the box (its faces included).
      void
      require_in_box(const SimulationState<dim> &state,
                     const std::string          &parameter,
                     const unsigned int          index) const;

      /// The cells on the line, all ranks': (centre height, phi), from the
      /// bottom up (collective).
      std::vector<std::pair<double, double>>
      column(const SimulationState<dim> &state);

    private:
      Point<dim - 1>            location;
      unsigned int              generation = ~0u;
      std::vector<unsigned int> cells;
    };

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
