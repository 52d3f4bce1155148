// IncompressibleMPM: the time step (advective, viscous and capillary limits)
// and its shortening after the pressure solve.
#include <deal.II/base/geometry_info.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/timer.h>

#include <impm/core/exceptions.h>
#include <impm/methods/explicit/explicit_mpm.templates.h>
#include <impm/methods/impm/incompressible_mpm.h>
#include <impm/particles/particle_properties.h>
#include <impm/core/phase_timer.h>
#include <impm/particles/shape_functions.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

namespace impm
{
  template <int dim>
  double
  IncompressibleMPM<dim>::stable_time_step(const double   cfl,
                                           const double   maximum,
                                           const bool     viscous_limit,
                                           TimeStepLimit &limit)
  {
    using Props = ParticleProperties<dim>;
    // The acceleration: |g|, or the last step's largest, whichever is more
    // (at a dam break's foot the pressure accelerates the water at ~2 g).
    const double g      = std::max(body_force.norm(), largest_acceleration);
    double       dt_adv = std::numeric_limits<double>::infinity();
    double       h_min  = std::numeric_limits<double>::infinity();
    for (const unsigned int c : mpm.occupied_cells())
      {
        const auto &cell = table.cells[c];
        double      v2   = 0;
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const auto props = particle.get_properties();
            double     s     = 0;
            for (unsigned int d = 0; d < dim; ++d)
              s += props[Props::velocity + d] * props[Props::velocity + d];
            v2 = std::max(v2, s);
          }
        const double h =
          *std::min_element(table.extents[c].begin(), table.extents[c].end());
        h_min          = std::min(h_min, h);
        const double v = std::sqrt(v2);
        const double dt =
          g > 0
            ? (std::sqrt(v2 + 2 * g * cfl * h) - v) / g
            : (v > 0 ? cfl * h / v : std::numeric_limits<double>::infinity());
        dt_adv = std::min(dt_adv, dt);
      }
    dt_adv = Utilities::MPI::min(dt_adv, grid.communicator);
    h_min  = Utilities::MPI::min(h_min, grid.communicator);
    // The points an inflow face injects move with its velocity at the
    // step's start (doc/geometry.md, "Inflow"), however slow the fluid in
    // the box: a jet into a tank at rest.
    double inflow_speed = 0;
    for (const auto &node : grid.inflow_dofs)
      inflow_speed = std::max(inflow_speed, std::abs(node.value));
    inflow_speed = Utilities::MPI::max(inflow_speed, grid.communicator);
    if (inflow_speed > 0)
      dt_adv = std::min(dt_adv, cfl * h_min / inflow_speed);
    const double dt_viscous   = viscous_limit
                                  ? cfl * fluid.viscous_time_step(h_min)
                                  : std::numeric_limits<double>::infinity();
    const double dt_capillary = cfl * fluid.capillary_time_step(h_min);
    double       dt           = dt_adv;
    limit                     = TimeStepLimit::advection;
    if (dt_viscous < dt)
      dt = dt_viscous, limit = TimeStepLimit::viscosity;
    if (dt_capillary < dt)
      dt = dt_capillary, limit = TimeStepLimit::capillary;
    // A solid's deviatoric stress is explicit: its shear wave, with the
    // modulus 2 mu (bounding the deviatoric longitudinal one, 2 mu (1 -
    // 1/dim)), crosses a cell in h / (sqrt(dim) c) at most (doc/
    // solids_and_fsi.md).
    if (solid_shear_wave_speed_2 > 0)
      {
        fluid_time_step = dt;
        const double dt_shear =
          cfl * h_min / std::sqrt(dim * 2 * solid_shear_wave_speed_2);
        if (dt_shear < dt)
          dt = dt_shear, limit = TimeStepLimit::shear_wave;
      }
    if (maximum > 0 && maximum < dt)
      dt = maximum, limit = TimeStepLimit::maximum;
    return dt;
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::crossing_bound() const
  {
    // The Q1 velocity anywhere is a convex combination of nodal values,
    // which are zero outside the active region, so the region's largest
    // nodal speed over the smallest occupied cell bounds the cells a point,
    // or an RK3 stage of it a cell on, moves per second: in almost every
    // step this cheap bound shows that no point crosses a cell, and the
    // points need not be visited.
    const Vector &v             = mpm.velocity_new;
    double        largest_speed = 0;
    for (const unsigned int k : mpm.active_dofs())
      largest_speed = std::max(largest_speed, std::abs(v.local_element(k)));
    return Utilities::MPI::max(largest_speed, table.communicator) /
           smallest_occupied_extent();
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::smallest_occupied_extent() const
  {
    double smallest = std::numeric_limits<double>::infinity();
    for (const unsigned int c : mpm.occupied_cells())
      for (const double h : table.extents[c])
        smallest = std::min(smallest, h);
    return Utilities::MPI::min(smallest, table.communicator);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::check_not_blown_up(const double cells,
                                             const double dt) const
  {
    // Ten cells is no longer an underestimated acceleration but a flow that
    // has blown up within the step.
    if (cells <= 10)
      return;
    std::ostringstream moved;
    moved << std::setprecision(3) << cells;
    throw RunFailure(
      "after the pressure solve the grid velocity would carry material "
      "points across " +
      moved.str() + " cells in the step of dt = " + Utilities::to_string(dt) +
      " s (the step was chosen for " + Utilities::to_string(shorten_to_cfl) +
      "): the pressure has blown up and the flow is unstable.");
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::scale_increment(const double ratio)
  {
    // v^{n+1} - v^n is linear in dt (gravity, viscous force, and the
    // pressure of (rho / dt) div v*, up to the correction of div v^n).
    Vector &v = mpm.velocity_new;
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      if (const unsigned int k = mpm.active_dofs()[a];
          mpm.mass.local_element(k) > 0)
        v.local_element(k) =
          mpm.velocity_old.local_element(k) +
          ratio * (v.local_element(k) - mpm.velocity_old.local_element(k));
    grid.local_velocity_constraints.distribute_and_import(v);
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::shorten_step(const double dt)
  {
    if (!(shorten_to_cfl > 0) || !(crossing_bound() * dt > 1))
      return dt;
    // The largest |v_d^{n+1}(x_p)| / h_d of the grid velocity at the
    // points: the cells per second they will move. (A node's own velocity
    // is no measure: one with a tiny mass may be far off, and the points
    // near it hardly see it.)
    double speed = 0;
    for (const unsigned int c : mpm.occupied_cells())
      for (const auto &particle :
           points.handler.particles_in_cell(table.cells[c]))
        {
          const Tensor<1, dim> u = velocity_at(c, particle.get_location());
          for (unsigned int d = 0; d < dim; ++d)
            speed = std::max(speed, std::abs(u[d]) / table.extents[c][d]);
        }
    speed = Utilities::MPI::max(speed, table.communicator);
    if (!(speed * dt > 1))
      return dt;
    check_not_blown_up(speed * dt, dt);
    // A point crosses at most one cell, whatever the CFL number.
    const double ratio = std::min(shorten_to_cfl, 1.) / (speed * dt);
    scale_increment(ratio);
    return ratio * dt;
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::shorten_path(const double dt)
  {
    if (!(shorten_to_cfl > 0) || !(crossing_bound() * dt > 1))
      return dt;
    // The largest move of a point along its RK3 path in cells, as G2P
    // will take it. Its stages see the velocity a cell on, which the
    // point's own speed in shorten_step() does not: at CFL 0.8 to 2 the
    // path crossed 1.01-1.06 cells where the point's speed stayed within
    // one (the Lobovsky dam break on 0.023 m cells; doc/
    // incompressible_mpm.md, "The time step").
    // The first stage's velocity is G2P's own (the cell's Q1 functions or
    // the uGIMP weights), from the engine's one grid-to-point loop.
    const auto largest_move = [&](const double step) {
      double move = 0;
      mpm.template for_each_point<ExplicitMPM<dim>::GridValues::value>(
        mpm.velocity_new,
        nullptr,
        [&](const unsigned int                                   c,
            typename ExplicitMPM<dim>::particle_iterator        &it,
            const PointGridValues<dim>                          &values) {
          const Point<dim> x0 = it->get_location();
          const Point<dim> x  = rk3_position(c, x0, values.velocity, step);
          for (unsigned int d = 0; d < dim; ++d)
            move =
              std::max(move, std::abs(x[d] - x0[d]) / table.extents[c][d]);
        });
      return Utilities::MPI::max(move, table.communicator);
    };
    double moved = largest_move(dt);
    if (!(moved > 1))
      return dt;
    check_not_blown_up(moved, dt);
    // The move is not linear in the ratio (the stages move with it):
    // shortened until it is within a cell, 4 times at most (G2P stops the
    // run if it is not), to 1e-3 below a cell, so that one shortening
    // mostly lands within it.
    double taken = dt;
    for (unsigned int i = 0; i < 4 && moved > 1; ++i)
      {
        const double ratio = std::min(shorten_to_cfl, 0.999) / moved;
        scale_increment(ratio);
        extrapolate_velocity(true); // the air's velocity from the new one
        taken *= ratio;
        moved = largest_move(taken);
      }
    return taken;
  }

  // The class is instantiated in incompressible_mpm.cc; these are its
  // members defined here.
#define IMPM_INSTANTIATE(dim)                                                \
  template double IncompressibleMPM<dim>::stable_time_step(const double,     \
                                                           const double,     \
                                                           const bool,       \
                                                           TimeStepLimit &); \
  template double IncompressibleMPM<dim>::shorten_step(const double);        \
  template double IncompressibleMPM<dim>::shorten_path(const double);        \
  template double IncompressibleMPM<dim>::crossing_bound() const;            \
  template double IncompressibleMPM<dim>::smallest_occupied_extent() const;  \
  template void   IncompressibleMPM<dim>::check_not_blown_up(const double,   \
                                                           const double)   \
    const;                                                                   \
  template void IncompressibleMPM<dim>::scale_increment(const double);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
