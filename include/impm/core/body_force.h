#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/tensor.h>

#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * The body force per unit mass of every method (seed 2 eq. 8: the nodal
   * external force m_p N_I b): gravity, and for a moving box the inertial
   * force of its frame, b(t) = g - a(t), with a(t) the box's acceleration
   * (`Gravity/Frame acceleration`). The scene is solved in the box's frame:
   * positions and velocities are relative to the box (doc/parameters.md,
   * "subsection Gravity").
   *
   * The methods hold a reference to value(), which update() sets at the
   * start of each step to b(t^n): the forcing is first order in time within
   * a step (doc/incompressible_mpm.md, "Body force").
   */
  template <int dim>
  class BodyForce
  {
  public:
    BodyForce();

    /// Declares subsection Gravity: `Vector` and `Frame acceleration`.
    static void
    declare_parameters(ParameterHandler &prm);

    /// Reads subsection Gravity; InputError for an expression that does not
    /// parse. Sets value() to b(0).
    void
    parse_parameters(ParameterHandler &prm);

    /// value() = g - a(@p time); a RunFailure naming the parameter when
    /// a(@p time) is not finite.
    void
    update(const double time);

    /// b at the time of the last update().
    const Tensor<1, dim> &
    value() const
    {
      return current;
    }

    /// g, `Gravity/Vector`.
    const Tensor<1, dim> &
    gravity() const
    {
      return gravity_vector;
    }

  private:
    Tensor<1, dim>                 gravity_vector;
    Tensor<1, dim>                 current;
    Functions::ParsedFunction<dim> frame_acceleration;
    std::string                    expression;
  };
} // namespace impm
