#include <deal.II/base/mpi.h>

#include <impm/critical_time_step.h>
#include <impm/exceptions.h>
#include <impm/parameter_tools.h>

#include <cmath>
#include <limits>

namespace impm
{
  template <int dim>
  void
  CriticalTimeStep<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Time stepping");
    prm.declare_entry(
      "Scheme",
      "USL",
      Patterns::Selection("USF|USL|MUSL"),
      "Explicit MPM scheme (seed 2 section 2): when the particle stress is "
      "updated. USF: first, from the P2G grid velocity; USL: last, from the "
      "updated grid velocity; MUSL: last, from the grid velocity of the "
      "remapped updated particle momentum (more stable, seed 2 section 4.2).");
    prm.declare_entry(
      "Critical time step formula",
      "original",
      Patterns::Selection("original"),
      "original: dt_cr = h / sqrt(M / min rho_p) over the cells holding "
      "material (seed 2 eq. 45), M the wave modulus (E in 1D, lambda + "
      "2 mu in 2D/3D).");
    prm.declare_entry("CFL number",
                      "0.5",
                      Patterns::Double(0),
                      "The time step is CFL number x critical time step; > 0.");
    prm.declare_entry("Maximum time step",
                      "1e30",
                      Patterns::Double(0),
                      "Upper bound of the adaptive time step (s), > 0.");
    prm.declare_entry(
      "Fixed time step",
      "0",
      Patterns::Double(0),
      "A constant time step (s); 0 means adaptive (CFL x critical).");
    prm.leave_subsection();
  }

  template <int dim>
  void
  CriticalTimeStep<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Time stepping");
    scheme            = prm.get("Scheme");
    formula           = prm.get("Critical time step formula");
    cfl_number        = prm.get_double("CFL number");
    maximum_time_step = prm.get_double("Maximum time step");
    fixed_time_step   = prm.get_double("Fixed time step");
    prm.leave_subsection();
    require_positive("Time stepping/CFL number", cfl_number);
    require_positive("Time stepping/Maximum time step", maximum_time_step);
  }

  template <int dim>
  double
  CriticalTimeStep<dim>::critical_time_step(
    const BackgroundGrid<dim> &grid,
    const MaterialPoints<dim> &points,
    const LinearElastic<dim>  &material) const
  {
    using Props = ParticleProperties<dim>;
    double dt   = std::numeric_limits<double>::max();
    for (const auto &cell : grid.get_triangulation().active_cell_iterators())
      {
        if (!cell->is_locally_owned() ||
            points.handler.n_particles_in_cell(cell) == 0)
          continue;
        double min_density = std::numeric_limits<double>::max();
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const auto props = particle.get_properties();
            min_density =
              std::min(min_density, props[Props::mass] / props[Props::volume]);
          }
        double h = std::numeric_limits<double>::max();
        for (unsigned int d = 0; d < dim; ++d)
          h = std::min(h, cell->extent_in_direction(d));
        dt = std::min(dt,
                      h / std::sqrt(material.wave_modulus() /
                                    min_density)); // eq. 45
      }
    return Utilities::MPI::min(dt, grid.communicator);
  }

  template <int dim>
  double
  CriticalTimeStep<dim>::time_step(const BackgroundGrid<dim> &grid,
                                   const MaterialPoints<dim> &points,
                                   const LinearElastic<dim>  &material) const
  {
    if (fixed_time_step > 0)
      return fixed_time_step;
    return std::min(maximum_time_step,
                    cfl_number * critical_time_step(grid, points, material));
  }

  template class CriticalTimeStep<1>;
  template class CriticalTimeStep<2>;
  template class CriticalTimeStep<3>;
} // namespace impm
