#include <deal.II/lac/vector.h>

#include <impm/core/body_force.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>

#include <cmath>
#include <sstream>

namespace impm
{
  template <int dim>
  BodyForce<dim>::BodyForce()
      : frame_acceleration(dim)
  {}

  template <int dim>
  void
  BodyForce<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Gravity");
    prm.declare_entry(
      "Vector",
      dim == 1 ? "0" : (dim == 2 ? "0, -9.81" : "0, -9.81, 0"),
      Patterns::List(Patterns::Double(), dim, dim),
      "Gravitational acceleration (m/s^2), Dimension components. y is up "
      "in 2D and 3D.");
    prm.enter_subsection("Frame acceleration");
    Functions::ParsedFunction<dim>::declare_parameters(prm, dim);
    prm.leave_subsection();
    prm.leave_subsection();
  }

  template <int dim>
  void
  BodyForce<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Gravity");
    gravity_vector = parse_point<dim>(prm, "Vector");
    prm.enter_subsection("Frame acceleration");
    expression = parse_function(frame_acceleration,
                                prm,
                                "Gravity/Frame acceleration");
    prm.leave_subsection();
    prm.leave_subsection();
    // With the default 0, b = g exactly; not finite at t = 0 is bad input.
    try
      {
        update(0);
      }
    catch (const RunFailure &failure)
      {
        throw InputError(failure.what());
      }
  }

  template <int dim>
  void
  BodyForce<dim>::update(const double time)
  {
    frame_acceleration.set_time(time);
    Vector<double> a(dim);
    frame_acceleration.vector_value(Point<dim>(), a);
    for (unsigned int d = 0; d < dim; ++d)
      current[d] = gravity_vector[d] - a[d];
    if (!std::isfinite(current.norm()))
      {
        std::ostringstream message;
        message << "Gravity/Frame acceleration/Function expression = "
                << expression << " is not finite at t = " << time
                << ": the box's acceleration must be finite at every time "
                   "of the run.";
        throw RunFailure(message.str());
      }
  }

  template class BodyForce<1>;
  template class BodyForce<2>;
  template class BodyForce<3>;
} // namespace impm
