#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/postprocess/postprocess_tools.h>

#include <algorithm>
#include <cmath>

namespace impm
{
  namespace postprocess_tools
  {
    const char *const axis_names[3] = {"x", "y", "z"};

    template <int dim>
    std::vector<Point<dim>>
    parse_point_list(const std::string &text, const std::string &parameter)
    {
      std::vector<Point<dim>> result;
      for (const std::string &item : Utilities::split_string_list(text, ';'))
        {
          if (item.empty())
            continue;
          const std::vector<std::string> coordinates =
            Utilities::split_string_list(item, ',');
          if (coordinates.size() != dim)
            throw InputError(parameter + " = " + text + ": the point <" + item +
                             "> has " + std::to_string(coordinates.size()) +
                             " coordinates, where " + std::to_string(dim) +
                             " are needed per point (points separated by "
                             "';').");
          Point<dim> p;
          for (unsigned int d = 0; d < dim; ++d)
            try
              {
                p[d] = Utilities::string_to_double(coordinates[d]);
              }
            catch (...)
              {
                throw InputError(parameter + " = " + text + ": <" +
                                 coordinates[d] + "> is not a number.");
              }
          // As parse_point(): a NaN or infinite coordinate matches no cell,
          // and the column would be read silently as empty.
          for (unsigned int d = 0; d < dim; ++d)
            if (!std::isfinite(p[d]))
              throw InputError(parameter + " = " + text + ": <" +
                               coordinates[d] +
                               "> is not allowed: coordinates must be "
                               "finite.");
          result.push_back(p);
        }
      return result;
    }

    template <int dim>
    void
    require_cell_fields(const SimulationState<dim> &state,
                        const std::string          &name)
    {
      if (state.level_set == nullptr)
        throw InputError("Postprocess/List of postprocessors names '" + name +
                         "', which needs the free surface of Method = iMPM "
                         "or WCMPM.");
    }

    template <int dim>
    void
    VerticalLine<dim>::require_in_box(const SimulationState<dim> &state,
                                      const std::string          &parameter,
                                      const unsigned int          index) const
    {
      for (unsigned int k = 0, d = 0; d < dim; ++d)
        if (d != 1)
          {
            const double x     = location[k++];
            const double lower = state.grid.lower_corner[d];
            const double upper = state.grid.upper_corner[d];
            if (x < lower || x > upper)
              throw InputError(
                parameter + ": location " + std::to_string(index) + " has " +
                axis_names[d] + " = " + number_text(x) +
                ", outside the box: it must lie in [" + number_text(lower) +
                ", " + number_text(upper) + "].");
          }
    }

    template <int dim>
    std::vector<std::pair<double, double>>
    VerticalLine<dim>::column(const SimulationState<dim> &state)
    {
      const auto &table = *state.cells;
      if (generation != table.generation)
        {
          cells.clear();
          for (const unsigned int c : table.owned_cells)
            {
              // Half-open cells, but the box's upper face belongs to the
              // cells below it: a line on the right wall is the wall's
              // column, not an empty one.
              bool on_line = true;
              for (unsigned int k = 0, d = 0; d < dim; ++d)
                if (d != 1)
                  {
                    const double x     = location[k++];
                    const double lower = table.lower[c][d];
                    const double upper = lower + table.extents[c][d];
                    on_line &=
                      x >= lower &&
                      (x < upper || (x >= state.grid.upper_corner[d] &&
                                     upper > state.grid.upper_corner[d] -
                                               0.5 * table.extents[c][d]));
                  }
              if (on_line)
                cells.push_back(c);
            }
          generation = table.generation;
        }
      const auto                            &phi = state.level_set->phi;
      std::vector<std::pair<double, double>> column;
      for (const unsigned int c : cells)
        column.emplace_back(table.centres[c][1], phi[c]);
      std::vector<std::pair<double, double>> all;
      for (const auto &part :
           Utilities::MPI::all_gather(state.grid.communicator, column))
        all.insert(all.end(), part.begin(), part.end());
      std::sort(all.begin(), all.end());
      return all;
    }

#define IMPM_INSTANTIATE(dim)                                                  \
  template std::vector<Point<dim>> parse_point_list<dim>(const std::string &,  \
                                                         const std::string &); \
  template void require_cell_fields<dim>(const SimulationState<dim> &,         \
                                         const std::string &);                 \
  template class VerticalLine<dim>;
    IMPM_INSTANTIATE(1)
    IMPM_INSTANTIATE(2)
    IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
  } // namespace postprocess_tools
} // namespace impm
