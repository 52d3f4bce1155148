// IncompressibleMPM: the velocity extrapolation (seed 1 section 4.4), the
// PIC/FLIP blend (eq. 54-55) and the RK3-TVD positions (section 6).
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
  void
  IncompressibleMPM<dim>::extrapolate_velocity(const bool into_air)
  {
    Vector &v = mpm.velocity_new;
    mark_fluid_nodes();
    extrapolate(v, into_air);
    grid.local_velocity_constraints.distribute_and_import(v);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::mark_fluid_nodes()
  {
    constexpr unsigned int n_vertices = 1u << dim;
    const auto            &cell_dofs  = mpm.local_cell_dofs();
    zero_in_region(fluid_node);
    for (const unsigned int c : level_set.owned_region)
      if (level_set.type[c] == CellType::fluid)
        for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            fluid_node.local_element(cell_dofs[c][vertex * dim + d]) = 1;
    fluid_node.compress(VectorOperation::max);
    fluid_node.update_ghost_values();
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::extrapolate(Vector &v, const bool into_air)
  {
    constexpr unsigned int n_vertices = 1u << dim;
    const Vector          &m          = mpm.mass;
    const auto            &cell_dofs  = mpm.local_cell_dofs();
    // Two passes of constant extrapolation, each from the nodes of a cell
    // that are sources into the others: first from the fluid nodes into the
    // air nodes next to them (the decoupled free-surface scheme of section
    // 4.4: the velocity just outside the surface is that just inside), then
    // from the nodes with mass into those without (the RK3 stages may
    // reach them).
    for (unsigned int pass = into_air ? 0 : 1; pass < 2; ++pass)
      {
        const auto is_source = [&](const unsigned int i) {
          return pass == 0 ? fluid_node.local_element(i) > 0 :
                             m.local_element(i) > 0;
        };
        zero_in_region(gradient); // scratch: sums
        zero_in_region(weight);   // scratch: counts
        for (const unsigned int c : level_set.owned_region)
          {
            const auto  &dofs      = cell_dofs[c];
            unsigned int n_sources = 0;
            for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
              n_sources += is_source(dofs[vertex * dim]);
            if (n_sources == 0 || n_sources == n_vertices)
              continue;
            for (unsigned int d = 0; d < dim; ++d)
              {
                double mean = 0;
                for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
                  if (is_source(dofs[vertex * dim + d]))
                    mean += v.local_element(dofs[vertex * dim + d]);
                mean /= n_sources;
                for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
                  if (!is_source(dofs[vertex * dim + d]))
                    {
                      gradient.local_element(dofs[vertex * dim + d]) += mean;
                      weight.local_element(dofs[vertex * dim + d]) += 1;
                    }
              }
          }
        gradient.compress(VectorOperation::add);
        weight.compress(VectorOperation::add);
        v.zero_out_ghost_values();
        for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
          if (const unsigned int k = mpm.active_dofs()[a];
              weight.local_element(k) > 0 &&
              (pass == 0 ? !(fluid_node.local_element(k) > 0)
                         : !(m.local_element(k) > 0) &&
                             !(fluid_node.local_element(k) > 0)))
            v.local_element(k) =
              gradient.local_element(k) / weight.local_element(k);
        v.update_ghost_values();
      }
  }

  // rk3_position() runs once per point and step in G2P (and again in
  // shorten_path() when a step may cross a cell), velocity_at() twice in it:
  // written per component on local indices, with the own cell tried before
  // the neighbours, the same operations in the same order as the Point and
  // Tensor arithmetic they replace (the same bits).
  template <int dim>
  Tensor<1, dim>
  IncompressibleMPM<dim>::velocity_at(const unsigned int c,
                                      const Point<dim>  &x) const
  {
    unsigned int k = c;
    if (!table.contains(c, x))
      {
        const int found = table.find_near(c, x);
        k               = found >= 0 ? found : c;
      }
    std::array<std::array<double, 2>, dim> w;
    for (unsigned int d = 0; d < dim; ++d)
      {
        // Outside the neighbourhood: the nearest point of the own cell.
        const double xi =
          std::min(1.,
                   std::max(0.,
                            (x[d] - table.lower[k][d]) / table.extents[k][d]));
        w[d] = {{1 - xi, xi}};
      }
    const auto    &dofs = mpm.local_cell_dofs()[k];
    const Vector  &v    = mpm.velocity_new;
    Tensor<1, dim> u;
    for (unsigned int vertex = 0; vertex < (1u << dim); ++vertex)
      {
        double N = 1;
        for (unsigned int d = 0; d < dim; ++d)
          N *= w[d][(vertex >> d) & 1];
        for (unsigned int d = 0; d < dim; ++d)
          {
            Assert(dofs[vertex * dim + d] != numbers::invalid_unsigned_int,
                   ExcInternalError());
            u[d] += N * v.local_element(dofs[vertex * dim + d]);
          }
      }
    return u;
  }

  template <int dim>
  Point<dim>
  IncompressibleMPM<dim>::rk3_position(const unsigned int    c,
                                       const Point<dim>     &x0,
                                       const Tensor<1, dim> &v0,
                                       const double          dt) const
  {
    // x1 = x0 + dt v0, x2 = 3/4 x0 + 1/4 (x1 + dt v(x1)),
    // x = 1/3 x0 + 2/3 (x2 + dt v(x2)).
    Point<dim> x1, x2, x;
    for (unsigned int d = 0; d < dim; ++d)
      x1[d] = x0[d] + dt * v0[d];
    const Tensor<1, dim> v1 = velocity_at(c, x1);
    for (unsigned int d = 0; d < dim; ++d)
      x2[d] = 0.75 * x0[d] + 0.25 * (x1[d] + dt * v1[d]);
    const Tensor<1, dim> v2 = velocity_at(c, x2);
    for (unsigned int d = 0; d < dim; ++d)
      x[d] = (1. / 3.) * x0[d] + (2. / 3.) * (x2[d] + dt * v2[d]);
    return x;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::grid_to_particles(const double dt)
  {
    using Props             = ParticleProperties<dim>;
    using particle_iterator = typename ExplicitMPM<dim>::particle_iterator;
    // With the implicit viscous step the fluid's points carry no deviatoric
    // stress: with solids the engine's internal force would take it again.
    const bool viscous = explicit_viscous_step();
    // The blend per unit time of the fluid's own step (fluid_time_step).
    const double chi        = fluid_time_step > dt ?
                                pic_fraction * dt / fluid_time_step :
                                pic_fraction;
    typename ExplicitMPM<dim>::InvertedVolumes inverted;

    double largest_increment = 0; // |sum N (v^{n+1} - v^n)|^2
    double largest_move      = 0; // |x^{n+1} - x^n|_d / h_d, in cells

    // Walls the points must not cross (the RK3 stages may overshoot by
    // round-off): every face but open and free ones.
    std::array<bool, 2 * dim> closed;
    for (unsigned int f = 0; f < 2 * dim; ++f)
      closed[f] = !pressure_problem.air_behind(f);

    const std::vector<double> &reported = reported_pressure();
    const auto update = [&](const unsigned int          c,
                            particle_iterator          &it,
                            const PointGridValues<dim> &values) {
      ArrayView<double> props = it->get_properties();
      // PIC/FLIP blend (eq. 54-55), the same for the solids' points: a
      // blend per body would move momentum between bodies that share nodes
      // (measured: +30 % in 0.3 s with FLIP for a solid in a drop, doc/
      // solids_and_fsi.md).
      for (unsigned int d = 0; d < dim; ++d)
        props[Props::velocity + d] =
          chi * values.velocity[d] +
          (1 - chi) * (props[Props::velocity + d] + values.increment[d]);
      largest_increment =
        std::max(largest_increment, values.increment.norm_square());

      const Point<dim> x0 = it->get_location();
      Point<dim>       x  = rk3_position(c, x0, values.velocity, dt);
      for (unsigned int d = 0; d < dim; ++d)
        {
          if (closed[2 * d] && x[d] < grid.lower_corner[d] &&
              grid.holds_at_wall(2 * d, x))
            x[d] = grid.lower_corner[d];
          if (closed[2 * d + 1] && x[d] > grid.upper_corner[d] &&
              grid.holds_at_wall(2 * d + 1, x))
            x[d] = grid.upper_corner[d];
        }
      for (unsigned int d = 0; d < dim; ++d)
        largest_move = std::max(largest_move,
                                std::abs(x[d] - x0[d]) *
                                  (1. / table.extents[c][d]));
      it->set_location(x);
      // The sort's first half, as in the explicit step: the new reference
      // location of a point that stayed in its cell, the others for
      // MaterialPoints::relocate().
      if (!MaterialPoints<dim>::locate_in_cell(*it,
                                               table.lower[c],
                                               table.extents[c]))
        mpm.leaving.push_back(it);

      // sigma = s - p I (eq. 24; only s enters the internal force), with
      // the cell's pressure.
      SymmetricTensor<2, dim> sigma;
      if (with_solids && Bodies<dim>::body_of(props.data()) > 0)
        {
          // Its model's stress from F (or the rate form) with the new grid
          // velocity, of which the deviator stays: the volumetric stress of
          // a solid in the projection is the pressure (doc/
          // solids_and_fsi.md).
          mpm.update_point_stress(
            props.data(), values.gradient, dt, it->get_id(), inverted);
          sigma = deviator(
            read_symmetric_tensor<dim>(&props[Props::stress]));
        }
      else if (viscous)
        sigma = fluid.deviatoric_stress(symmetrize(values.gradient));
      const double p_cell = level_set.type[c] == CellType::fluid
                              ? reported[c]
                              : 0.;
      for (unsigned int d = 0; d < dim; ++d)
        sigma[d][d] -= p_cell;
      write_symmetric_tensor(sigma, &props[Props::stress]);
    };
    using GridValues          = typename ExplicitMPM<dim>::GridValues;
    constexpr unsigned int moving = GridValues::value | GridValues::increment;
    mpm.leaving.clear();
    if (viscous || with_solids)
      mpm.template for_each_point<moving | GridValues::gradient>(
        mpm.velocity_new, &mpm.velocity_old, update);
    else
      mpm.template for_each_point<moving>(mpm.velocity_new,
                                          &mpm.velocity_old,
                                          update);
    if (with_solids)
      mpm.check_volumes(inverted, dt);

    // The largest acceleration of a point in this step, pressure included:
    // the next step's advective limit uses it (at least |g|).
    largest_acceleration =
      std::sqrt(Utilities::MPI::max(largest_increment, table.communicator)) /
      dt;
    // A point that crosses more than a cell per step has outrun the grid
    // (the RK3 stages and the sort look one cell away): the step is beyond
    // a stability limit, typically a fixed one. The margin is round-off: a
    // body falling from rest at CFL 0.5 moves g dt^2 = 2 CFL h, exactly one
    // cell, in its first step (the advective limit counts a dt^2 / 2, the
    // update a dt^2), and RK3 lands it a few ulp beyond.
    largest_move = Utilities::MPI::max(largest_move, table.communicator);
    if (largest_move > 1 + 1e-9)
      {
        std::ostringstream moved;
        moved << std::setprecision(3) << largest_move;
        throw RunFailure(
          "a material point moved " + moved.str() +
          " cells in one step of dt = " + Utilities::to_string(dt) +
          " s: the step is beyond a stability limit of iMPM (advection, "
          "viscosity or capillary waves; the run's last line names the limits) "
          "and the flow has become unstable; lower Time stepping/Fixed time "
          "step or the CFL number.");
      }
  }

  // The class is instantiated in incompressible_mpm.cc; these are its
  // members defined here.
#define IMPM_INSTANTIATE(dim)                                              \
  template void IncompressibleMPM<dim>::extrapolate_velocity(const bool);  \
  template void IncompressibleMPM<dim>::extrapolate(Vector &, const bool); \
  template void IncompressibleMPM<dim>::mark_fluid_nodes();                \
  template Tensor<1, dim> IncompressibleMPM<dim>::velocity_at(             \
    const unsigned int,                                                    \
    const Point<dim> &) const;                                             \
  template Point<dim> IncompressibleMPM<dim>::rk3_position(                \
    const unsigned int,                                                    \
    const Point<dim> &,                                                    \
    const Tensor<1, dim> &,                                                \
    const double) const;                                                   \
  template void IncompressibleMPM<dim>::grid_to_particles(const double);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
