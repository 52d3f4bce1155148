#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/postprocess/fluid_postprocessors.h>
#include <impm/particles/particle_properties.h>
#include <impm/postprocess/postprocessors.h>

#include <limits>
#include <sstream>

namespace impm
{
  namespace
  {
    const char *axis_names[] = {"x", "y", "z"};
  }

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
                           " coordinates; Dimension = " + std::to_string(dim) +
                           " needs " + std::to_string(dim) +
                           " per point, points separated by ';'.");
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
        result.push_back(p);
      }
    return result;
  }

  template <int dim>
  std::vector<std::string>
  EnergyPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names = {"kinetic_energy", "strain_energy"};
    for (unsigned int d = 0; d < dim; ++d)
      names.push_back(std::string("momentum_") + axis_names[d]);
    return names;
  }

  template <int dim>
  std::vector<double>
  EnergyPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    using Props = ParticleProperties<dim>;
    std::vector<double> v(2 + dim, 0.0);
    for (const auto &particle : state.points.handler)
      {
        const auto   props = particle.get_properties();
        const double m     = props[Props::mass];
        for (unsigned int d = 0; d < dim; ++d)
          {
            v[0] +=
              0.5 * m * props[Props::velocity + d] * props[Props::velocity + d];
            v[2 + d] += m * props[Props::velocity + d];
          }
        if (state.material != nullptr)
          v[1] += props[Props::volume] *
                  state.material->strain_energy_density(
                    read_symmetric_tensor<dim>(&props[Props::stress]));
      }
    Utilities::MPI::sum(v, state.grid.communicator, v);
    return v;
  }

  template <int dim>
  PointDisplacementPostprocessor<dim>::PointDisplacementPostprocessor(
    const std::vector<Point<dim>> &points)
      : requested(points)
  {}

  template <int dim>
  std::vector<std::string>
  PointDisplacementPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (unsigned int i = 0; i < requested.size(); ++i)
      for (unsigned int d = 0; d < dim; ++d)
        names.push_back("displacement_" + std::to_string(i) + "_" +
                        axis_names[d]);
    return names;
  }

  template <int dim>
  std::string
  PointDisplacementPostprocessor<dim>::save_state() const
  {
    std::string text;
    for (const auto id : tracked_ids)
      text += (text.empty() ? "" : " ") + std::to_string(id);
    return text;
  }

  template <int dim>
  void
  PointDisplacementPostprocessor<dim>::load_state(const std::string &text)
  {
    std::istringstream    in(text);
    types::particle_index id;
    tracked_ids.clear();
    while (in >> id)
      tracked_ids.push_back(id);
    if (tracked_ids.size() != requested.size())
      throw InputError(
        "the checkpoint tracks " + std::to_string(tracked_ids.size()) +
        " points for Postprocess/Point displacement/Points, "
        "this run gives " +
        std::to_string(requested.size()) + "; resume with the same Points.");
  }

  template <int dim>
  void
  PointDisplacementPostprocessor<dim>::initialize(
    const SimulationState<dim> &state)
  {
    using Props = ParticleProperties<dim>;
    tracked_ids.clear();
    for (const Point<dim> &target : requested)
      {
        // Nearest initial position; ties go to the smallest id on any rank
        // count.
        std::pair<double, types::particle_index> best(
          std::numeric_limits<double>::max(),
          0);
        for (const auto &particle : state.points.handler)
          {
            const auto props = particle.get_properties();
            Point<dim> initial;
            for (unsigned int d = 0; d < dim; ++d)
              initial[d] = props[Props::initial_position + d];
            const std::pair<double, types::particle_index> candidate(
              initial.distance(target),
              particle.get_id());
            best = std::min(best, candidate);
          }
        const auto all =
          Utilities::MPI::all_gather(state.grid.communicator, best);
        tracked_ids.push_back(std::min_element(all.begin(), all.end())->second);
      }
  }

  template <int dim>
  std::vector<double>
  PointDisplacementPostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    using Props = ParticleProperties<dim>;
    std::vector<double> v(dim * tracked_ids.size(), 0.0);
    for (const auto &particle : state.points.handler)
      for (unsigned int i = 0; i < tracked_ids.size(); ++i)
        if (particle.get_id() == tracked_ids[i])
          {
            const auto props = particle.get_properties();
            for (unsigned int d = 0; d < dim; ++d)
              v[dim * i + d] =
                particle.get_location()[d] - props[Props::initial_position + d];
          }
    // A tracked point that left through an open face reads 0.
    Utilities::MPI::sum(v, state.grid.communicator, v);
    return v;
  }

  template <int dim>
  ErrorNormPostprocessor<dim>::ErrorNormPostprocessor(ParameterHandler &prm)
      : exact_displacement(dim)
  {
    prm.enter_subsection("Exact displacement");
    exact_displacement.parse_parameters(prm);
    prm.leave_subsection();
  }

  template <int dim>
  std::vector<std::string>
  ErrorNormPostprocessor<dim>::column_names() const
  {
    return {"error_norm"};
  }

  template <int dim>
  std::vector<double>
  ErrorNormPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    using Props = ParticleProperties<dim>;
    exact_displacement.set_time(state.time);
    double         e = 0;
    Vector<double> exact(dim);
    for (const auto &particle : state.points.handler)
      {
        const auto props = particle.get_properties();
        Point<dim> initial;
        for (unsigned int d = 0; d < dim; ++d)
          initial[d] = props[Props::initial_position + d];
        exact_displacement.vector_value(initial, exact);
        double squared = 0;
        for (unsigned int d = 0; d < dim; ++d)
          {
            const double error =
              particle.get_location()[d] - initial[d] - exact[d];
            squared += error * error;
          }
        e += squared * props[Props::volume]; // eq. 81
      }
    return {Utilities::MPI::sum(e, state.grid.communicator)};
  }

  template <int dim>
  void
  Postprocessors<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Postprocess");
    prm.declare_entry(
      "Output interval",
      "0.1",
      Patterns::Double(0),
      "Simulated time (s) between two outputs (statistics.csv rows and "
      "VTU files), > 0. The initial state and the end time are always "
      "written.");
    prm.declare_entry(
      "Output format",
      "vtu",
      Patterns::Selection("vtu|hdf5|none"),
      "vtu: particles_NNNNN.pvtu and grid_NNNNN.pvtu with particles.pvd and "
      "grid.pvd for ParaView; hdf5: particles_NNNNN.h5 and grid_NNNNN.h5 "
      "(parallel HDF5, one file for all ranks) with particles.xdmf and "
      "grid.xdmf for ParaView (Xdmf reader); none: only statistics.csv.");
    prm.declare_entry(
      "List of postprocessors",
      "",
      Patterns::MultipleSelection(
        "energy|point displacement|error norm|front position|pressure "
        "probes|surface height|crater depth|pressure statistics|pressure "
        "error|fluid statistics|solver"),
      "Comma list of postprocessors that add columns to statistics.csv.");
    prm.enter_subsection("Point displacement");
    prm.declare_entry(
      "Points",
      "",
      Patterns::Anything(),
      "Initial positions 'x[,y[,z]]; ...' whose nearest material points are "
      "tracked; columns displacement_<i>_<x|y|z>.");
    prm.leave_subsection();
    prm.enter_subsection("Error norm");
    prm.enter_subsection("Exact displacement");
    Functions::ParsedFunction<dim>::declare_parameters(prm, dim);
    prm.leave_subsection();
    prm.leave_subsection();
    declare_fluid_postprocessor_parameters<dim>(prm);
    prm.leave_subsection();
  }

  template <int dim>
  void
  Postprocessors<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Postprocess");
    output_interval = prm.get_double("Output interval");
    if (!(output_interval > 0))
      throw InputError(
        "Postprocess/Output interval = " + prm.get("Output interval") +
        " is not allowed: it must be > 0.");
    output_format = prm.get("Output format");
    // deal.II 9.4's HDF5 writer refuses points in one space dimension.
    if (dim == 1 && output_format == "hdf5")
      throw InputError("Postprocess/Output format = hdf5 is not available "
                       "with Dimension = 1 (deal.II writes HDF5 only for 2 "
                       "or 3 space dimensions): use vtu.");
    postprocessors.clear();
    for (const std::string &name :
         Utilities::split_string_list(prm.get("List of postprocessors")))
      if (name == "energy")
        postprocessors.push_back(std::make_unique<EnergyPostprocessor<dim>>());
      else if (name == "point displacement")
        {
          prm.enter_subsection("Point displacement");
          const auto points =
            parse_point_list<dim>(prm.get("Points"),
                                  "Postprocess/Point displacement/Points");
          prm.leave_subsection();
          if (points.empty())
            throw InputError(
              "Postprocess/List of postprocessors names 'point displacement' "
              "but Postprocess/Point displacement/Points is empty.");
          postprocessors.push_back(
            std::make_unique<PointDisplacementPostprocessor<dim>>(points));
        }
      else if (name == "error norm")
        {
          prm.enter_subsection("Error norm");
          postprocessors.push_back(
            std::make_unique<ErrorNormPostprocessor<dim>>(prm));
          prm.leave_subsection();
        }
      else
        postprocessors.push_back(create_fluid_postprocessor<dim>(name, prm));
    prm.leave_subsection();
  }

  template <int dim>
  void
  Postprocessors<dim>::initialize(const SimulationState<dim> &state)
  {
    for (auto &p : postprocessors)
      p->initialize(state);
  }

  template <int dim>
  void
  Postprocessors<dim>::save(SavedState &state) const
  {
    state.set("n_postprocessors", double(postprocessors.size()));
    for (unsigned int i = 0; i < postprocessors.size(); ++i)
      state.set_string("postprocessor_" + std::to_string(i),
                       postprocessors[i]->save_state());
  }

  template <int dim>
  void
  Postprocessors<dim>::load(const SavedState &state)
  {
    // The statistics columns were checked already: the same list.
    for (unsigned int i = 0; i < postprocessors.size(); ++i)
      postprocessors[i]->load_state(
        state.get_string("postprocessor_" + std::to_string(i)));
  }

  template <int dim>
  std::vector<std::string>
  Postprocessors<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (const auto &p : postprocessors)
      for (const auto &n : p->column_names())
        names.push_back(n);
    return names;
  }

  template <int dim>
  std::vector<double>
  Postprocessors<dim>::values(const SimulationState<dim> &state) const
  {
    std::vector<double> v;
    for (const auto &p : postprocessors)
      for (const double x : p->values(state))
        v.push_back(x);
    return v;
  }

#define IMPM_INSTANTIATE(dim)                                                 \
  template class EnergyPostprocessor<dim>;                                    \
  template class PointDisplacementPostprocessor<dim>;                         \
  template class ErrorNormPostprocessor<dim>;                                 \
  template class Postprocessors<dim>;                                         \
  template std::vector<Point<dim>> parse_point_list<dim>(const std::string &, \
                                                         const std::string &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
