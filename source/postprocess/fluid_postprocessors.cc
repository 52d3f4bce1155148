#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/postprocess/fluid_postprocessors.h>
#include <impm/particles/particle_properties.h>

#include <algorithm>
#include <limits>

namespace impm
{
  namespace
  {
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
    bool
    cell_contains(const CellTable<dim> &table,
                  const unsigned int    c,
                  const Point<dim>     &p)
    {
      for (unsigned int d = 0; d < dim; ++d)
        if (p[d] < table.lower[c][d] ||
            p[d] > table.lower[c][d] + table.extents[c][d])
          return false;
      return true;
    }
  } // namespace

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
    return {Utilities::MPI::max(front, state.grid.communicator)};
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
    require_cell_fields(s, "pressure probes");
    for (unsigned int i = 0; i < probes.size(); ++i)
      if (!s.grid.box_contains(probes[i]))
        throw InputError("Postprocess/Pressure probes/Points: point " +
                         std::to_string(i) + " lies outside the grid.");
  }

  template <int dim>
  std::vector<double>
  PressureProbesPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    const auto         &table = *state.cells;
    std::vector<double> sum(probes.size(), 0.), found(probes.size(), 0.);
    for (unsigned int i = 0; i < probes.size(); ++i)
      for (const unsigned int c : table.owned_cells)
        if (cell_contains(table, c, probes[i]))
          {
            // On a face between two cells, the first owned one counts.
            if (state.level_set->type[c] == CellType::fluid)
              sum[i] = (*state.pressure)[c];
            found[i] = 1;
            break;
          }
    // Ties between ranks: the mean of the cells that hold the point.
    Utilities::MPI::sum(sum, state.grid.communicator, sum);
    Utilities::MPI::sum(found, state.grid.communicator, found);
    for (unsigned int i = 0; i < probes.size(); ++i)
      sum[i] = found[i] > 0 ? sum[i] / found[i] : 0.;
    return sum;
  }

  template <int dim>
  std::vector<std::string>
  SurfaceHeightPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (unsigned int i = 0; i < locations.size(); ++i)
      names.push_back("surface_height_" + std::to_string(i));
    return names;
  }

  template <int dim>
  void
  SurfaceHeightPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    require_cell_fields(s, "surface height");
  }

  namespace
  {
    /// The cells on the vertical line through @p location (x in 2D, x,z in
    /// 3D), all ranks': (centre height, phi), from the bottom up.
    template <int dim>
    std::vector<std::pair<double, double>>
    vertical_column(const SimulationState<dim> &state,
                    const Point<dim - 1>       &location)
    {
      const auto &table = *state.cells;
      const auto &phi   = state.level_set->phi;
      std::vector<std::pair<double, double>> column;
      for (const unsigned int c : table.owned_cells)
        {
          bool on_line = true;
          for (unsigned int k = 0, d = 0; d < dim; ++d)
            if (d != 1)
              {
                const double x = location[k++];
                on_line &= x >= table.lower[c][d] &&
                           x < table.lower[c][d] + table.extents[c][d];
              }
          if (on_line)
            column.emplace_back(table.centres[c][1], phi[c]);
        }
      std::vector<std::pair<double, double>> all;
      for (const auto &part :
           Utilities::MPI::all_gather(state.grid.communicator, column))
        all.insert(all.end(), part.begin(), part.end());
      std::sort(all.begin(), all.end());
      return all;
    }

    /// The height where phi changes sign between entries i and i + 1 of a
    /// column (linear between the centres).
    inline double
    crossing(const std::vector<std::pair<double, double>> &all,
             const unsigned int                            i)
    {
      return all[i].first + (all[i + 1].first - all[i].first) *
                              all[i].second /
                              (all[i].second - all[i + 1].second);
    }
  } // namespace

  template <int dim>
  std::vector<double>
  SurfaceHeightPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    std::vector<double> heights;
    for (const auto &location : locations)
      {
        const auto all    = vertical_column(state, location);
        double     height = state.grid.lower_corner[1];
        for (unsigned int i = all.size(); i-- > 0;)
          if (all[i].second < 0)
            {
              if (i + 1 == all.size())
                height = state.grid.upper_corner[1];
              else
                height = crossing(all, i);
              break;
            }
        heights.push_back(height);
      }
    return heights;
  }

  template <int dim>
  void
  CraterDepthPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    require_cell_fields(s, "crater depth");
  }

  template <int dim>
  std::vector<double>
  CraterDepthPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    // From the bottom up: the first fluid cell followed by air (the bottom
    // itself if the crater reaches it, the top if the column is full).
    const auto all    = vertical_column(state, axis);
    double     height = state.grid.lower_corner[1];
    if (!all.empty() && all[0].second < 0)
      {
        height = state.grid.upper_corner[1];
        for (unsigned int i = 0; i + 1 < all.size(); ++i)
          if (all[i + 1].second >= 0)
            {
              height = crossing(all, i);
              break;
            }
      }
    return {height - surface_height};
  }

  template <int dim>
  void
  PressureStatisticsPostprocessor<dim>::initialize(
    const SimulationState<dim> &s)
  {
    require_cell_fields(s, "pressure statistics");
  }

  template <int dim>
  std::vector<double>
  PressureStatisticsPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    double sum = 0, sum2 = 0, n = 0; // eq. 56
    for (const unsigned int c : state.cells->owned_cells)
      if (state.level_set->type[c] == CellType::fluid)
        {
          const double p = (*state.pressure)[c];
          sum += p;
          sum2 += (p - reference) * (p - reference);
          ++n;
        }
    const MPI_Comm comm = state.grid.communicator;
    sum                 = Utilities::MPI::sum(sum, comm);
    sum2                = Utilities::MPI::sum(sum2, comm);
    n                   = Utilities::MPI::sum(n, comm);
    if (n == 0)
      return {0., 0.};
    return {sum / n / reference, std::sqrt(sum2 / n) / std::abs(reference)};
  }

  template <int dim>
  PressureErrorPostprocessor<dim>::PressureErrorPostprocessor(
    ParameterHandler &prm)
  {
    prm.enter_subsection("Exact pressure");
    exact_pressure.parse_parameters(prm);
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressureErrorPostprocessor<dim>::initialize(const SimulationState<dim> &s)
  {
    require_cell_fields(s, "pressure error");
  }

  template <int dim>
  std::vector<double>
  PressureErrorPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    exact_pressure.set_time(state.time);
    const auto &table = *state.cells;
    double      error = 0;
    for (const unsigned int c : table.owned_cells)
      {
        if (!state.level_set->interior_fluid(table, c))
          continue;
        const double exact = exact_pressure.value(table.centres[c]);
        if (exact != 0)
          error = std::max(error,
                           std::abs((*state.pressure)[c] - exact) /
                             std::abs(exact));
      }
    return {Utilities::MPI::max(error, state.grid.communicator)};
  }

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
      for (const unsigned int c : state.cells->owned_cells)
        n_fluid += state.level_set->type[c] == CellType::fluid;
    const MPI_Comm comm = state.grid.communicator;
    return {Utilities::MPI::sum(mass, comm),
            std::sqrt(Utilities::MPI::max(speed2, comm)),
            Utilities::MPI::sum(n_fluid, comm)};
  }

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

  template <int dim>
  void
  declare_fluid_postprocessor_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Front position");
    prm.declare_entry("Height",
                      "0",
                      Patterns::Double(0),
                      "Points lower than this above the bottom count for the "
                      "front (m); 0 means one coarse cell.");
    prm.leave_subsection();
    prm.enter_subsection("Pressure probes");
    prm.declare_entry("Points",
                      "",
                      Patterns::Anything(),
                      "Probe positions 'x,y[,z]; ...'; columns pressure_<i>.");
    prm.leave_subsection();
    prm.enter_subsection("Surface height");
    prm.declare_entry("Locations",
                      "",
                      Patterns::Anything(),
                      "Horizontal positions 'x; x; ...' (2D) or 'x,z; ...' "
                      "(3D); columns surface_height_<i>.");
    prm.leave_subsection();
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
    prm.enter_subsection("Pressure statistics");
    prm.declare_entry("Reference pressure",
                      "0",
                      Patterns::Double(),
                      "p_ref of seed 1 eq. 56 (Pa), not 0: e.g. the Laplace "
                      "pressure gamma / R (2D) or 2 gamma / R (3D) of a "
                      "drop.");
    prm.leave_subsection();
    prm.enter_subsection("Pressure error");
    prm.enter_subsection("Exact pressure");
    Functions::ParsedFunction<dim>::declare_parameters(prm, 1);
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  std::unique_ptr<Postprocessor<dim>>
  create_fluid_postprocessor(const std::string &name, ParameterHandler &prm)
  {
    if (name == "front position")
      {
        prm.enter_subsection("Front position");
        const double height = prm.get_double("Height");
        prm.leave_subsection();
        return std::make_unique<FrontPositionPostprocessor<dim>>(height);
      }
    if (name == "pressure probes")
      {
        prm.enter_subsection("Pressure probes");
        const auto points =
          parse_point_list<dim>(prm.get("Points"),
                                "Postprocess/Pressure probes/Points");
        prm.leave_subsection();
        if (points.empty())
          throw InputError("Postprocess/List of postprocessors names "
                           "'pressure probes' but Postprocess/Pressure "
                           "probes/Points is empty.");
        return std::make_unique<PressureProbesPostprocessor<dim>>(points);
      }
    if (name == "surface height")
      {
        if constexpr (dim > 1)
          {
            prm.enter_subsection("Surface height");
            const auto locations = parse_point_list<dim - 1>(
              prm.get("Locations"), "Postprocess/Surface height/Locations");
            prm.leave_subsection();
            if (locations.empty())
              throw InputError("Postprocess/List of postprocessors names "
                               "'surface height' but Postprocess/Surface "
                               "height/Locations is empty.");
            return std::make_unique<SurfaceHeightPostprocessor<dim>>(
              locations);
          }
        throw InputError("Postprocess/List of postprocessors: 'surface "
                         "height' needs Dimension 2 or 3.");
      }
    if (name == "crater depth")
      {
        if constexpr (dim > 1)
          {
            prm.enter_subsection("Crater depth");
            const std::string text = prm.get("Axis");
            const auto        axis =
              parse_point_list<dim - 1>(text, "Postprocess/Crater depth/Axis");
            const double height = prm.get_double("Initial surface height");
            prm.leave_subsection();
            if (axis.size() != 1)
              throw InputError("Postprocess/Crater depth/Axis = '" +
                               text +
                               "' must be one position ('x' in 2D, 'x,z' in "
                               "3D).");
            return std::make_unique<CraterDepthPostprocessor<dim>>(axis[0],
                                                                   height);
          }
        throw InputError("Postprocess/List of postprocessors: 'crater "
                         "depth' needs Dimension 2 or 3.");
      }
    if (name == "pressure statistics")
      {
        prm.enter_subsection("Pressure statistics");
        const double reference = prm.get_double("Reference pressure");
        const std::string text = prm.get("Reference pressure");
        prm.leave_subsection();
        if (reference == 0)
          throw InputError("Postprocess/Pressure statistics/Reference "
                           "pressure = " + text +
                           " is not allowed: p* and L2 divide by it (give "
                           "the expected pressure, not 0).");
        return std::make_unique<PressureStatisticsPostprocessor<dim>>(
          reference);
      }
    if (name == "pressure error")
      {
        prm.enter_subsection("Pressure error");
        auto p = std::make_unique<PressureErrorPostprocessor<dim>>(prm);
        prm.leave_subsection();
        return p;
      }
    if (name == "fluid statistics")
      return std::make_unique<FluidStatisticsPostprocessor<dim>>();
    if (name == "solver")
      return std::make_unique<SolverPostprocessor<dim>>();
    return nullptr;
  }

  template class FrontPositionPostprocessor<2>;
  template class FrontPositionPostprocessor<3>;
  template class PressureProbesPostprocessor<2>;
  template class PressureProbesPostprocessor<3>;
  template class SurfaceHeightPostprocessor<2>;
  template class SurfaceHeightPostprocessor<3>;
  template class CraterDepthPostprocessor<2>;
  template class CraterDepthPostprocessor<3>;
  template class PressureStatisticsPostprocessor<2>;
  template class PressureStatisticsPostprocessor<3>;
  template class PressureErrorPostprocessor<2>;
  template class PressureErrorPostprocessor<3>;
  template void declare_fluid_postprocessor_parameters<1>(ParameterHandler &);
  template void declare_fluid_postprocessor_parameters<2>(ParameterHandler &);
  template void declare_fluid_postprocessor_parameters<3>(ParameterHandler &);
  template std::unique_ptr<Postprocessor<1>>
  create_fluid_postprocessor<1>(const std::string &, ParameterHandler &);
  template std::unique_ptr<Postprocessor<2>>
  create_fluid_postprocessor<2>(const std::string &, ParameterHandler &);
  template std::unique_ptr<Postprocessor<3>>
  create_fluid_postprocessor<3>(const std::string &, ParameterHandler &);
} // namespace impm
