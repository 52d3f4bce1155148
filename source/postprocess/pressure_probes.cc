#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace impm
{
  /// `pressure probes`: the cell pressure at each of `Points` (the cell
  /// that holds the point; 0 in air), columns pressure_<i>. A probe in an
  /// obstacle's cell (a sensor on its face, placed a little inside) reads
  /// the nearest cell beside the obstacle (doc/geometry.md). Needs the
  /// cell fields of Method = iMPM or WCMPM.
  template <int dim>
  class PressureProbesPostprocessor : public Postprocessor<dim>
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
    std::vector<Point<dim>> probes;

    /// Per probe, found once per grid (CellTable::generation), so that a
    /// row costs the probes, not the grid's cells: the first owned cell
    /// that holds it (-1: none), and for a probe in the obstacle the owned
    /// cell with an obstacle face nearest to it (-1: none) and the squared
    /// distance to that cell's closed box.
    mutable unsigned int        generation = ~0u;
    mutable std::vector<int>    holding_cell, nearest_cell;
    mutable std::vector<double> nearest_distance2;
  };

  template <int dim>
  void
  PressureProbesPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure probes");
    prm.declare_entry("Points",
                      "",
                      Patterns::Anything(),
                      "Probe positions 'x,y[,z]; ...'; columns pressure_<i>.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressureProbesPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure probes");
    probes = parse_point_list<dim>(prm.get("Points"),
                                   "Postprocess/Pressure probes/Points");
    prm.leave_subsection();
    if (probes.empty())
      throw InputError("Postprocess/List of postprocessors names "
                       "'pressure probes' but Postprocess/Pressure "
                       "probes/Points is empty.");
  }

  template <int dim>
  std::vector<std::string>
  PressureProbesPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (unsigned int i = 0; i < probes.size(); ++i)
      names.push_back("pressure_" + std::to_string(i));
    return names;
  }

  template <int dim>
  void
  PressureProbesPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    postprocess_tools::require_cell_fields(s, "pressure probes");
    for (unsigned int i = 0; i < probes.size(); ++i)
      if (!s.grid.box_contains(probes[i]))
        {
          std::string point, lower, upper;
          for (unsigned int d = 0; d < dim; ++d)
            {
              const std::string separator = d == 0 ? "" : ", ";
              point += separator + number_text(probes[i][d]);
              lower += separator + number_text(s.grid.lower_corner[d]);
              upper += separator + number_text(s.grid.upper_corner[d]);
            }
          throw InputError("Postprocess/Pressure probes/Points: point " +
                           std::to_string(i) + " <" + point +
                           "> lies outside the box: every point must lie "
                           "between Grid/Lower corner <" +
                           lower + "> and Grid/Upper corner <" + upper + ">.");
        }
  }

  template <int dim>
  std::vector<double>
  PressureProbesPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    const auto      &table    = *state.cells;
    constexpr double infinity = std::numeric_limits<double>::infinity();
    if (generation != table.generation)
      {
        holding_cell.assign(probes.size(), -1);
        nearest_cell.assign(probes.size(), -1);
        nearest_distance2.assign(probes.size(), infinity);
        for (unsigned int i = 0; i < probes.size(); ++i)
          for (const unsigned int c : table.owned_cells)
            if (table.contains(c, probes[i]))
              {
                // On a face between two cells, the first owned one counts.
                holding_cell[i] = c;
                break;
              }
        // A probe in the obstacle: the cell with an obstacle face nearest
        // to it (distance to the cell's closed box), over all ranks below.
        for (unsigned int i = 0; i < probes.size(); ++i)
          if (state.grid.obstacle.contains(probes[i]))
            for (const unsigned int c : table.owned_cells)
              for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
                if (f->neighbor < 0 && f->boundary_id == 2 * dim)
                  {
                    double d2 = 0;
                    for (unsigned int d = 0; d < dim; ++d)
                      {
                        const double below = table.lower[c][d] - probes[i][d];
                        const double above = probes[i][d] - table.lower[c][d] -
                                             table.extents[c][d];
                        const double out = std::max({below, above, 0.});
                        d2 += out * out;
                      }
                    if (d2 < nearest_distance2[i])
                      {
                        nearest_distance2[i] = d2;
                        nearest_cell[i]      = c;
                      }
                    break;
                  }
        generation = table.generation;
      }
    const auto fluid_pressure = [&](const int c) {
      return state.level_set->type[c] == CellType::fluid ? (*state.pressure)[c]
                                                         : 0.;
    };
    std::vector<double> sum(probes.size(), 0.), found(probes.size(), 0.);
    for (unsigned int i = 0; i < probes.size(); ++i)
      if (holding_cell[i] >= 0)
        {
          sum[i]   = fluid_pressure(holding_cell[i]);
          found[i] = 1;
        }
    std::vector<double> least(probes.size());
    Utilities::MPI::min(nearest_distance2, state.grid.communicator, least);
    for (unsigned int i = 0; i < probes.size(); ++i)
      if (found[i] == 0 && std::isfinite(nearest_distance2[i]) &&
          nearest_distance2[i] == least[i])
        sum[i] = fluid_pressure(nearest_cell[i]), found[i] = 1;
    // Ties between ranks: the mean of the cells that hold the point.
    Utilities::MPI::sum(sum, state.grid.communicator, sum);
    Utilities::MPI::sum(found, state.grid.communicator, found);
    for (unsigned int i = 0; i < probes.size(); ++i)
      sum[i] = found[i] > 0 ? sum[i] / found[i] : 0.;
    return sum;
  }

  IMPM_REGISTER_POSTPROCESSOR(
    PressureProbesPostprocessor,
    "pressure probes",
    "pressure_<i>: the cell pressure at each of Pressure probes/Points (0 in "
    "air); iMPM or WCMPM.")
} // namespace impm
