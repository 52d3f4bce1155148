#include <deal.II/base/mpi.h>
#include <deal.II/base/point.h>

#include <impm/core/exceptions.h>
#include <impm/particles/particle_properties.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

#include <algorithm>
#include <limits>
#include <sstream>

namespace impm
{
  /**
   * `point displacement`: displacement of the material point whose initial
   * position is nearest each of `Points` (subsection Point displacement).
   */
  template <int dim>
  class PointDisplacementPostprocessor : public Postprocessor<dim>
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
    /// The tracked ids: the nearest point may have left meanwhile, so a
    /// resumed run must not search again (doc/checkpoint.md).
    std::string
    save_state() const override;
    void
    load_state(const std::string &text) override;

  private:
    std::vector<Point<dim>>            requested;
    std::vector<types::particle_index> tracked_ids;
  };

  template <int dim>
  void
  PointDisplacementPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Point displacement");
    prm.declare_entry(
      "Points",
      "",
      Patterns::Anything(),
      "Initial positions 'x[,y[,z]]; ...' whose nearest material points are "
      "tracked; columns displacement_<i>_<x|y|z>.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  PointDisplacementPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Point displacement");
    requested = parse_point_list<dim>(prm.get("Points"),
                                      "Postprocess/Point displacement/Points");
    prm.leave_subsection();
    if (requested.empty())
      throw InputError(
        "Postprocess/List of postprocessors names 'point displacement' "
        "but Postprocess/Point displacement/Points is empty.");
  }

  template <int dim>
  std::vector<std::string>
  PointDisplacementPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (unsigned int i = 0; i < requested.size(); ++i)
      for (unsigned int d = 0; d < dim; ++d)
        names.push_back("displacement_" + std::to_string(i) + "_" +
                        postprocess_tools::axis_names[d]);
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

  IMPM_REGISTER_POSTPROCESSOR(
    PointDisplacementPostprocessor,
    "point displacement",
    "displacement_<i>_<x|y|z>: the displacement of the material point whose "
    "initial position is nearest each of Point displacement/Points.")
} // namespace impm
