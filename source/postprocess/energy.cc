#include <deal.II/base/mpi.h>

#include <impm/particles/particle_properties.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

namespace impm
{
  /**
   * `energy`: kinetic energy sum m v^2 / 2, strain energy (the material
   * model's: V sigma:eps / 2 for the linear elastic model, doc/explicit_mpm.md,
   * V_0 psi(F) for the finite-strain ones, doc/solids_and_fsi.md) and the
   * total momentum.
   */
  template <int dim>
  class EnergyPostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;
  };

  template <int dim>
  std::vector<std::string>
  EnergyPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names = {"kinetic_energy", "strain_energy"};
    for (unsigned int d = 0; d < dim; ++d)
      names.push_back(std::string("momentum_") +
                      postprocess_tools::axis_names[d]);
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
        if (state.bodies != nullptr)
          v[1] += (*state.bodies)[state.bodies->size() == 1 ?
                                    0 :
                                    Bodies<dim>::body_of(props.data())]
                    .strain_energy(props);
      }
    Utilities::MPI::sum(v, state.grid.communicator, v);
    return v;
  }

  IMPM_REGISTER_POSTPROCESSOR(
    EnergyPostprocessor,
    "energy",
    "kinetic_energy, strain_energy and momentum_<x|y|z>: the sums over the "
    "material points.")
} // namespace impm
