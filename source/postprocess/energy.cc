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
   * total momentum; with several bodies also each body's kinetic and
   * strain energy, kinetic_energy_<k> and strain_energy_<k>.
   */
  template <int dim>
  class EnergyPostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override;
    void
    initialize(const SimulationState<dim> &state) override
    {
      n_bodies = state.bodies != nullptr ? state.bodies->size() : 1;
    }
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    /// Per-body columns only for more than one body.
    unsigned int n_bodies = 1;
  };

  template <int dim>
  std::vector<std::string>
  EnergyPostprocessor<dim>::column_names() const
  {
    std::vector<std::string> names = {"kinetic_energy", "strain_energy"};
    for (unsigned int d = 0; d < dim; ++d)
      names.push_back(std::string("momentum_") +
                      postprocess_tools::axis_names[d]);
    if (n_bodies > 1)
      for (unsigned int k = 0; k < n_bodies; ++k)
        {
          names.push_back("kinetic_energy_" + std::to_string(k));
          names.push_back("strain_energy_" + std::to_string(k));
        }
    return names;
  }

  template <int dim>
  std::vector<double>
  EnergyPostprocessor<dim>::values(const SimulationState<dim> &state) const
  {
    using Props = ParticleProperties<dim>;
    const unsigned int  per_body = n_bodies > 1 ? 2 * n_bodies : 0;
    std::vector<double> v(2 + dim + per_body, 0.0);
    for (const auto &particle : state.points.handler)
      {
        const auto         props = particle.get_properties();
        const double       m     = props[Props::mass];
        const unsigned int body =
          n_bodies > 1 ? Bodies<dim>::body_of(props.data()) : 0;
        double kinetic = 0;
        for (unsigned int d = 0; d < dim; ++d)
          {
            // Summed into v[0] as before the bodies (the same round-off).
            const double e =
              0.5 * m * props[Props::velocity + d] * props[Props::velocity + d];
            v[0] += e;
            kinetic += e;
            v[2 + d] += m * props[Props::velocity + d];
          }
        const double strain = state.bodies != nullptr ?
                                (*state.bodies)[body].strain_energy(props) :
                                0.;
        v[1] += strain;
        if (per_body > 0)
          {
            v[2 + dim + 2 * body] += kinetic;
            v[2 + dim + 2 * body + 1] += strain;
          }
      }
    Utilities::MPI::sum(v, state.grid.communicator, v);
    return v;
  }

  IMPM_REGISTER_POSTPROCESSOR(
    EnergyPostprocessor,
    "energy",
    "kinetic_energy, strain_energy and momentum_<x|y|z>: the sums over the "
    "material points; with several bodies (Bodies) also kinetic_energy_<k> "
    "and strain_energy_<k> of each body k.")
} // namespace impm
