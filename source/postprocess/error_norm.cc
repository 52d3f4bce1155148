#include <deal.II/base/mpi.h>
#include <deal.II/base/parsed_function.h>

#include <impm/core/collective_check.h>
#include <impm/core/parameter_tools.h>
#include <impm/particles/particle_properties.h>
#include <impm/postprocess/interface.h>

namespace impm
{
  /**
   * `error norm`: e = sum_p |u_p - u*_p|^2 V_p (seed 2 eq. 81), u_p the
   * point's displacement and u*_p the `Exact displacement` function (dim
   * components of x and t) at the point's initial position (the material
   * coordinate, which the paper's small-deformation solutions use;
   * doc/validation.md).
   */
  template <int dim>
  class ErrorNormPostprocessor : public Postprocessor<dim>
  {
  public:
    ErrorNormPostprocessor()
        : exact_displacement(dim)
    {}

    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm) override;

    std::vector<std::string>
    column_names() const override
    {
      return {"error_norm"};
    }
    void
    initialize(const SimulationState<dim> &state) override;
    std::vector<double>
    values(const SimulationState<dim> &state) const override;

  private:
    mutable Functions::ParsedFunction<dim> exact_displacement;
    std::string                            expression;
  };

  template <int dim>
  void
  ErrorNormPostprocessor<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Error norm");
    prm.enter_subsection("Exact displacement");
    Functions::ParsedFunction<dim>::declare_parameters(prm, dim);
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  ErrorNormPostprocessor<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Error norm");
    prm.enter_subsection("Exact displacement");
    expression = parse_function(exact_displacement,
                                prm,
                                "Postprocess/Error norm/Exact displacement");
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  ErrorNormPostprocessor<dim>::initialize(const SimulationState<dim> &state)
  {
    // A u* that is not a number at a point's initial position is bad
    // input; one that becomes so later makes error_norm nan.
    using Props = ParticleProperties<dim>;
    exact_displacement.set_time(state.time);
    Vector<double> exact(dim);
    collective_check<InputError>(state.grid.communicator, [&]() {
      for (const auto &particle : state.points.handler)
        {
          Point<dim> initial;
          for (unsigned int d = 0; d < dim; ++d)
            initial[d] =
              particle.get_properties()[Props::initial_position + d];
          exact_displacement.vector_value(initial, exact);
          for (unsigned int d = 0; d < dim; ++d)
            require_finite_value("Postprocess/Error norm/Exact displacement",
                                 expression,
                                 initial,
                                 exact[d]);
        }
    });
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
        e += squared * props[Props::volume]; // seed 2 eq. 81
      }
    return {Utilities::MPI::sum(e, state.grid.communicator)};
  }

  IMPM_REGISTER_POSTPROCESSOR(
    ErrorNormPostprocessor,
    "error norm",
    "error_norm: sum over the points of |u - u*|^2 V, u* the Error "
    "norm/Exact displacement function at the initial position (seed 2 eq. "
    "81).")
} // namespace impm
