#include <deal.II/base/geometry_info.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/timer.h>

#include <impm/core/exceptions.h>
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
  std::string
  time_step_limit_name(const TimeStepLimit limit)
  {
    switch (limit)
      {
        case TimeStepLimit::advection:
          return "advection";
        case TimeStepLimit::viscosity:
          return "viscosity";
        case TimeStepLimit::capillary:
          return "capillary";
        case TimeStepLimit::maximum:
          return "maximum time step";
        case TimeStepLimit::fixed:
          return "fixed time step";
      }
    return "";
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Incompressible");
    prm.declare_entry("PIC fraction",
                      "0.03",
                      Patterns::Double(0, 1),
                      "chi of eq. 54: the particle velocity is chi times the "
                      "interpolated grid velocity (PIC) plus 1 - chi times "
                      "the old one with the interpolated increment (FLIP); "
                      "in [0, 1].");
    prm.declare_entry(
      "Hourglass damping",
      "0.05",
      Patterns::Double(0),
      "alpha_h of eq. 53; a pure hourglass mode is damped by the factor "
      "1 - 2^dim alpha_h per step, so alpha_h must lie in [0, 2^-dim].");
    prm.declare_entry(
      "Free surface",
      "particles",
      Patterns::Selection("particles|advected level set"),
      "particles: the level set is rebuilt from the material points every "
      "step (seed 1 eq. 33-34); advected level set: built from the points "
      "once, then carried by the grid velocity (eq. 35, WENO3 and RK3-TVD) "
      "and reinitialised (eq. 36) every 5 steps, kept within half a cell "
      "of the particle-built surface; needs a grid without refinement.");
    prm.leave_subsection();
    PressurePoissonProblem<dim>::declare_parameters(prm);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Incompressible");
    pic_fraction     = prm.get_double("PIC fraction");
    hourglass.alpha  = prm.get_double("Hourglass damping");
    advected_surface = prm.get("Free surface") == "advected level set";
    const std::string alpha_text = prm.get("Hourglass damping");
    prm.leave_subsection();
    const double alpha_max = 1. / (1u << dim);
    if (hourglass.alpha > alpha_max)
      throw InputError("Incompressible/Hourglass damping = " + alpha_text +
                       " is not allowed: it must lie in [0, " +
                       Utilities::to_string(alpha_max) + "] in " +
                       std::to_string(dim) +
                       "D (a larger value reverses the modes).");
    pressure_problem.parse_parameters(prm);
    pressure_problem.boundary_types = grid.boundary_types;
  }

  template <int dim>
  IncompressibleMPM<dim>::IncompressibleMPM(const BackgroundGrid<dim> &grid,
                                            MaterialPoints<dim>       &points,
                                            ExplicitMPM<dim>          &mpm,
                                            const NewtonianFluid<dim> &fluid,
                                            const Tensor<1, dim>      &gravity,
                                            CellTable<dim>            &table,
                                            LevelSet<dim> &level_set)
      : table(table)
      , level_set(level_set)
      , grid(grid)
      , points(points)
      , mpm(mpm)
      , fluid(fluid)
      , gravity(gravity)
  {
    pressure_problem.boundary_types = grid.boundary_types;
    if (fluid.surface_tension > 0) // eq. 42: p_fs = p_air + gamma kappa
      pressure_problem.surface_pressure = [this](const unsigned int f,
                                                 const int          a,
                                                 const double       theta) {
        return this->fluid.surface_tension * curvature.at_crossing(f, a, theta);
      };
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::update_dof_cache()
  {
    table.update(grid.get_triangulation());
    if (dof_cache_generation == table.generation && !cell_dofs.empty())
      return;
    dof_cache_generation = table.generation;
    cell_dofs.assign(table.n_cells(), {});
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (cell->is_artificial())
          continue;
        cell->get_dof_indices(dofs);
        for (unsigned int v = 0; v < (1u << dim); ++v)
          for (unsigned int c = 0; c < dim; ++c)
            cell_dofs[cell->active_cell_index()][v][c] =
              dofs[grid.local_dof[v][c]];
      }
    gradient.reinit(mpm.mass);
    weight.reinit(mpm.mass);
    fluid_node.reinit(mpm.mass);
    for (Vector *field : {&gradient, &weight, &fluid_node})
      if (std::find(mpm.nodal_fields.begin(), mpm.nodal_fields.end(), field) ==
          mpm.nodal_fields.end())
        mpm.nodal_fields.push_back(field);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::update_free_surface()
  {
    update_dof_cache();
    Timer                     timer;
    std::optional<PhaseTimer> phase;
    phase.emplace(mpm.timer, "level set");
    if (!advected_surface || !surface_initialized)
      {
        // The particle-built surface (eq. 33-34); the advected one starts
        // from it and is carried on at the end of each step.
        level_set.compute(table, points);
        if (advected_surface)
          {
            AdvectedLevelSet<dim>::check_uniform(table);
            surface_initialized = true;
          }
      }
    else // the cells this step visits: around the points
      level_set.update_region(table, points);
    phase.reset();
    if (fluid.surface_tension > 0)
      {
        PhaseTimer curvature_phase(mpm.timer, "curvature");
        curvature.compute(table, level_set);
      }
    level_set_time += timer.wall_time();
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::stable_time_step(const double   cfl,
                                           const double   maximum,
                                           TimeStepLimit &limit) const
  {
    using Props = ParticleProperties<dim>;
    // The acceleration: |g|, or the last step's largest, whichever is more
    // (at a dam break's foot the pressure accelerates the water at ~2 g).
    const double g      = std::max(gravity.norm(), largest_acceleration);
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
    dt_adv                    = Utilities::MPI::min(dt_adv, grid.communicator);
    h_min                     = Utilities::MPI::min(h_min, grid.communicator);
    const double dt_viscous   = cfl * fluid.viscous_time_step(h_min);
    const double dt_capillary = cfl * fluid.capillary_time_step(h_min);
    double       dt           = dt_adv;
    limit                     = TimeStepLimit::advection;
    if (dt_viscous < dt)
      dt = dt_viscous, limit = TimeStepLimit::viscosity;
    if (dt_capillary < dt)
      dt = dt_capillary, limit = TimeStepLimit::capillary;
    if (maximum > 0 && maximum < dt)
      dt = maximum, limit = TimeStepLimit::maximum;
    return dt;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::divergence_at_centres(const Vector        &v,
                                                std::vector<double> &div)
  {
    constexpr unsigned int n_vertices = 1u << dim;
    const double           half_power = 1. / (1u << (dim - 1));
    div.assign(table.n_cells(), 0.);
    for (const unsigned int c : level_set.owned_region)
      {
        if (level_set.type[c] != CellType::fluid)
          continue;
        double sum = 0; // eq. 29 at the centre: dN/dx_d = +-(1/2)^(dim-1)/h_d
        for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            sum += (((vertex >> d) & 1) ? 1. : -1.) / table.extents[c][d] *
                   v(cell_dofs[c][vertex][d]);
        div[c] = half_power * sum;
      }
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::nodal_pressure_gradient(Vector &grad)
  {
    const auto &p        = pressure_problem.pressure;
    const auto &phi      = level_set.phi;
    const auto &type     = level_set.type;
    const auto  ghost_of = [&](const unsigned int fluid_cell,
                              const unsigned int air_cell) {
      // eq. 40: p_G = (p_fs + (theta - 1) p_F) / theta
      const double t =
        PressurePoissonProblem<dim>::theta(phi[fluid_cell], phi[air_cell]);
      const double p_fs =
        pressure_problem.surface_pressure_at(fluid_cell, air_cell, t);
      return (p_fs + (t - 1) * p[fluid_cell]) / t;
    };
    zero_in_region(grad);
    zero_in_region(weight);
    for (const unsigned int c : level_set.owned_region)
      for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
        {
          // Each face once: from its lower cell, from the finer side of a
          // hanging face, and at the boundary.
          if (f->relation == 2 || (f->relation == 0 && !f->upper))
            continue;
          const bool fluid_c = type[c] == CellType::fluid;
          double     g       = 0; // d p / d x_direction on the face
          if (f->neighbor < 0)
            {
              if (!fluid_c)
                continue;
              if (pressure_problem.air_behind(f->boundary_id))
                {
                  const double p_ghost = // theta = 1/2
                    2 * pressure_problem.surface_pressure_at(c, -1, 0.5) - p[c];
                  g =
                    (f->upper ? p_ghost - p[c] : p[c] - p_ghost) / f->distance;
                }
              // A solid wall: grad p . n = 0 on it (section 4.3).
            }
          else
            {
              const unsigned int n       = f->neighbor;
              const bool         fluid_n = type[n] == CellType::fluid;
              if (!fluid_c && !fluid_n) // beta = 0 (eq. 49)
                continue;
              double p_c = fluid_c ? p[c] : ghost_of(n, c);
              double p_n = fluid_n ? p[n] : ghost_of(c, n);
              if (pressure_problem.hanging_face_is_fluid(table, *f, c))
                {
                  // The fine side of a hanging face: the mean of the fine
                  // cells against the coarse one, as in the Poisson flux.
                  p_c = 0;
                  for (unsigned int k = f->group_begin; k < f->group_end; ++k)
                    p_c += p[table.group_cells[k]];
                  p_c /= f->group_end - f->group_begin;
                }
              g = (f->upper ? p_n - p_c : p_c - p_n) / f->distance;
            }
          const unsigned int face = 2 * f->direction + f->upper;
          for (unsigned int i = 0; i < GeometryInfo<dim>::vertices_per_face;
               ++i)
            {
              const auto dof =
                cell_dofs[c][GeometryInfo<dim>::face_to_cell_vertices(face, i)]
                         [f->direction];
              grad(dof) += g;
              weight(dof) += 1;
            }
        }
    grad.compress(VectorOperation::add);
    weight.compress(VectorOperation::add);
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      {
        const unsigned int k = mpm.active_dofs()[a];
        if (weight.local_element(k) > 0) // w = beta / sum beta (eq. 47-51)
          grad.local_element(k) /= weight.local_element(k);
      }
    grad.update_ghost_values();
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::extrapolate_velocity(const bool into_air)
  {
    constexpr unsigned int n_vertices = 1u << dim;
    Vector                &v          = mpm.velocity_new;
    const Vector          &m          = mpm.mass;

    // Fluid nodes: the vertices of fluid cells.
    zero_in_region(fluid_node);
    for (const unsigned int c : level_set.owned_region)
      if (level_set.type[c] == CellType::fluid)
        for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            fluid_node(cell_dofs[c][vertex][d]) = 1;
    fluid_node.compress(VectorOperation::max);
    fluid_node.update_ghost_values();

    // Two passes of constant extrapolation, each from the nodes of a cell
    // that are sources into the others: first from the fluid nodes into the
    // air nodes next to them (the decoupled free-surface scheme of section
    // 4.4: the velocity just outside the surface is that just inside), then
    // from the nodes with mass into those without (the RK3 stages may
    // reach them).
    for (unsigned int pass = into_air ? 0 : 1; pass < 2; ++pass)
      {
        const auto is_source = [&](const types::global_dof_index i) {
          return pass == 0 ? fluid_node(i) > 0 : m(i) > 0;
        };
        zero_in_region(gradient); // scratch: sums
        zero_in_region(weight);   // scratch: counts
        for (const unsigned int c : level_set.owned_region)
          {
            unsigned int n_sources = 0;
            for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
              n_sources += is_source(cell_dofs[c][vertex][0]);
            if (n_sources == 0 || n_sources == n_vertices)
              continue;
            for (unsigned int d = 0; d < dim; ++d)
              {
                double mean = 0;
                for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
                  if (is_source(cell_dofs[c][vertex][d]))
                    mean += v(cell_dofs[c][vertex][d]);
                mean /= n_sources;
                for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
                  if (!is_source(cell_dofs[c][vertex][d]))
                    {
                      gradient(cell_dofs[c][vertex][d]) += mean;
                      weight(cell_dofs[c][vertex][d]) += 1;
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
    v.zero_out_ghost_values();
    grid.local_velocity_constraints.distribute(v);
    v.update_ghost_values();
  }

  template <int dim>
  Tensor<1, dim>
  IncompressibleMPM<dim>::velocity_at(const unsigned int c,
                                      const Point<dim>  &x) const
  {
    const int                              found = table.find_near(c, x);
    const unsigned int                     k     = found >= 0 ? found : c;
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
    Tensor<1, dim> u;
    for (unsigned int vertex = 0; vertex < (1u << dim); ++vertex)
      {
        double N = 1;
        for (unsigned int d = 0; d < dim; ++d)
          N *= w[d][(vertex >> d) & 1];
        for (unsigned int d = 0; d < dim; ++d)
          u[d] += N * mpm.velocity_new(cell_dofs[k][vertex][d]);
      }
    return u;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::grid_to_particles(const double dt)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = 1u << dim;
    const bool             viscous    = fluid.viscosity > 0;
    const double           chi        = pic_fraction;
    Q1Shape<dim>           shape;

    double largest_increment = 0; // |sum N (v^{n+1} - v^n)|^2
    double largest_move      = 0; // |x^{n+1} - x^n|_d / h_d, in cells

    // Walls the points must not cross (the RK3 stages may overshoot by
    // round-off): every face but open and free ones.
    std::array<bool, 2 * dim> closed;
    for (unsigned int f = 0; f < 2 * dim; ++f)
      closed[f] = !pressure_problem.air_behind(f);

    for (const unsigned int c : mpm.occupied_cells())
      {
        const auto             &cell = table.cells[c];
        std::array<double, dim> inverse_h;
        for (unsigned int d = 0; d < dim; ++d)
          inverse_h[d] = 1. / table.extents[c][d];
        std::array<std::array<double, dim>, n_vertices> v_new, dv;
        for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            {
              const auto i     = cell_dofs[c][vertex][d];
              v_new[vertex][d] = mpm.velocity_new(i);
              dv[vertex][d]    = v_new[vertex][d] - mpm.velocity_old(i);
            }
        const double p_cell = level_set.type[c] == CellType::fluid
                                ? pressure_problem.pressure[c]
                                : 0.;
        for (auto &particle : points.handler.particles_in_cell(cell))
          {
            ArrayView<double> props = particle.get_properties();
            Tensor<1, dim>    v_grid, increment;
            Tensor<2, dim>    velocity_gradient;
            if (mpm.gimp != nullptr)
              {
                const auto &gimp_weights = mpm.evaluate_gimp(c, particle);
                for (unsigned int k = 0; k < gimp_weights.n; ++k)
                  for (unsigned int d = 0; d < dim; ++d)
                    {
                      const auto   i = gimp_weights.dofs[k][d];
                      const double v = mpm.velocity_new(i);
                      v_grid[d] += gimp_weights.value[k] * v;
                      increment[d] +=
                        gimp_weights.value[k] * (v - mpm.velocity_old(i));
                      if (viscous)
                        for (unsigned int e = 0; e < dim; ++e)
                          velocity_gradient[d][e] +=
                            v * gimp_weights.gradient[k][e];
                    }
              }
            else
              {
                shape.evaluate(particle.get_reference_location(), inverse_h);
                for (unsigned int vertex = 0; vertex < n_vertices; ++vertex)
                  for (unsigned int d = 0; d < dim; ++d)
                    {
                      v_grid[d] += shape.value[vertex] * v_new[vertex][d];
                      increment[d] += shape.value[vertex] * dv[vertex][d];
                      if (viscous)
                        for (unsigned int e = 0; e < dim; ++e)
                          velocity_gradient[d][e] +=
                            v_new[vertex][d] * shape.gradient[e][vertex];
                    }
              }
            // PIC/FLIP blend (eq. 54-55).
            for (unsigned int d = 0; d < dim; ++d)
              props[Props::velocity + d] =
                chi * v_grid[d] +
                (1 - chi) * (props[Props::velocity + d] + increment[d]);
            largest_increment =
              std::max(largest_increment, increment.norm_square());

            // RK3-TVD in the (frozen) new grid velocity.
            const Point<dim> x0 = particle.get_location();
            const Point<dim> x1 = x0 + dt * v_grid;
            const Point<dim> x2 =
              0.75 * x0 + 0.25 * (x1 + dt * velocity_at(c, x1));
            Point<dim> x =
              (1. / 3.) * x0 + (2. / 3.) * (x2 + dt * velocity_at(c, x2));
            for (unsigned int d = 0; d < dim; ++d)
              {
                if (closed[2 * d] && x[d] < grid.lower_corner[d])
                  x[d] = grid.lower_corner[d];
                if (closed[2 * d + 1] && x[d] > grid.upper_corner[d])
                  x[d] = grid.upper_corner[d];
              }
            for (unsigned int d = 0; d < dim; ++d)
              largest_move =
                std::max(largest_move, std::abs(x[d] - x0[d]) * inverse_h[d]);
            particle.set_location(x);

            // sigma = s - p I (eq. 24; only s enters the internal force).
            SymmetricTensor<2, dim> sigma;
            if (viscous)
              sigma = fluid.deviatoric_stress(symmetrize(velocity_gradient));
            for (unsigned int d = 0; d < dim; ++d)
              sigma[d][d] -= p_cell;
            write_symmetric_tensor(sigma, &props[Props::stress]);
          }
      }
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

  template <int dim>
  double
  IncompressibleMPM<dim>::step(const std::function<double()> &choose_time_step,
                               const double                   time)
  {
    Timer timer;
    update_dof_cache();
    mpm.internal_force = fluid.viscosity > 0
                           ? ExplicitMPM<dim>::InternalForce::deviatoric
                           : ExplicitMPM<dim>::InternalForce::none;
    mpm.viscosity      = fluid.viscosity;
    // 3, first: the free surface needs the points only, and it gives the
    // cells this step visits (LevelSet::region).
    update_free_surface();
    timer.restart();
    mpm.update_active_region(level_set.region);
    // 1-2: P2G and v* (eq. 26).
    mpm.particle_to_grid(/*forces=*/true);
    mpm.mass.update_ghost_values();
    double dt = 0;
    {
      PhaseTimer phase(mpm.timer, "time step");
      dt = choose_time_step();
    }
    mpm.update_grid(dt, time);
    transfer_time += timer.wall_time();

    // 4: the pressure Poisson problem, laplacian p = (rho / dt) div v*.
    timer.restart();
    std::optional<PhaseTimer> phase;
    phase.emplace(mpm.timer, "pressure gradient");
    if (advected_surface) // fluid cells may have nodes without material
      extrapolate_velocity(false);
    divergence_at_centres(mpm.velocity_new, divergence);
    laplacian.assign(divergence.size(), 0.);
    for (const unsigned int c : level_set.region)
      laplacian[c] = fluid.density / dt * divergence[c];
    phase.reset(); // the solve has its own phases
    pressure_problem.timer_output = mpm.timer;
    pressure_problem.solve(table, level_set, laplacian);
    phase.emplace(mpm.timer, "pressure gradient");

    // 5: v = v* - dt / rho grad p at the nodes with mass (eq. 25).
    nodal_pressure_gradient(gradient);
    Vector      &v     = mpm.velocity_new;
    const double scale = dt / fluid.density;
    v.zero_out_ghost_values();
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      if (const unsigned int k = mpm.active_dofs()[a];
          mpm.mass.local_element(k) > 0)
        v.local_element(k) -= scale * gradient.local_element(k);
    grid.local_velocity_constraints.distribute(v);
    v.update_ghost_values();
    const double dt_taken = shorten_step(dt);

    // How far the nodal correction is from a projection: the divergence
    // at the centres of the interior fluid cells before and after.
    {
      std::vector<double> &after = laplacian; // scratch
      divergence_at_centres(v, after);
      double before_2 = 0, after_2 = 0;
      for (const unsigned int c : level_set.owned_region)
        {
          if (!level_set.interior_fluid(table, c))
            continue;
          before_2 += divergence[c] * divergence[c];
          after_2 += after[c] * after[c];
        }
      before_2 = Utilities::MPI::sum(before_2, table.communicator);
      after_2  = Utilities::MPI::sum(after_2, table.communicator);
      if (before_2 > 0)
        {
          const double ratio    = std::sqrt(after_2 / before_2);
          last_divergence_ratio = ratio;
          divergence_ratio_max  = std::max(divergence_ratio_max, ratio);
          divergence_ratio_sum += ratio;
          ++n_divergence_ratios;
        }
    }
    pressure_time += timer.wall_time();
    phase.reset();

    // 6-8: hourglass damping, extrapolation, G2P, sort.
    timer.restart();
    {
      PhaseTimer phase(mpm.timer, "hourglass damping");
      hourglass.apply(grid, table, mpm.occupied_cells(), v);
    }
    {
      PhaseTimer phase(mpm.timer, "G2P");
      extrapolate_velocity(true); // applies the velocity conditions
      grid_to_particles(dt_taken);
    }
    {
      PhaseTimer phase(mpm.timer, "sort");
      points.sort_into_cells(grid, table, time + dt_taken);
    }
    if (advected_surface)
      {
        PhaseTimer phase(mpm.timer, "advected level set");
        advect_free_surface(dt_taken);
      }
    transfer_time += timer.wall_time();
    mpm.previous_dt = dt_taken;
    return dt_taken;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::advect_free_surface(const double dt)
  {
    Timer timer;
    // The grid velocity at the centres: the mean of the cell's vertices
    // (the Q1 interpolant at the centre), extrapolated beyond the surface.
    const Vector &v = mpm.velocity_new;
    centre_velocity.resize(table.n_cells());
    for (const unsigned int c : table.owned_cells)
      {
        Tensor<1, dim> u;
        for (unsigned int vertex = 0; vertex < (1u << dim); ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            u[d] += v(cell_dofs[c][vertex][d]);
        centre_velocity[c] = u / (1u << dim);
      }
    advected.advect(table, centre_velocity, dt, level_set.phi);
    // The points keep the advected surface honest: it may not stray more
    // than half a cell from the particle-built one (a simple form of the
    // particle level set of Enright et al. 2002), so that no fluid cell
    // lies far from the material and no material far in the air.
    particle_surface.compute(table, points);
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      {
        const double band = 0.5 * *std::min_element(table.extents[c].begin(),
                                                    table.extents[c].end());
        level_set.phi[c] =
          std::max(particle_surface.phi[c] - band,
                   std::min(particle_surface.phi[c] + band, level_set.phi[c]));
      }
    if (++n_advections % reinitialization_interval == 0)
      advected.reinitialize(table, level_set.phi, reinitialization_iterations);
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      level_set.type[c] =
        level_set.phi[c] < 0 ? CellType::fluid : CellType::air;
    level_set_time += timer.wall_time();
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::shorten_step(const double dt)
  {
    if (!(shorten_to_cfl > 0))
      return dt;
    Vector &v = mpm.velocity_new;
    // The Q1 velocity at a point of a cell is a convex combination of the
    // cell's vertex values, so the vertices bound it: in almost every step
    // this cheap bound shows that no point crosses a cell, and the points
    // need not be visited.
    double bound = 0;
    for (const unsigned int c : mpm.occupied_cells())
      for (unsigned int vertex = 0; vertex < (1u << dim); ++vertex)
        for (unsigned int d = 0; d < dim; ++d)
          bound = std::max(bound,
                           std::abs(v(cell_dofs[c][vertex][d])) /
                             table.extents[c][d]);
    bound = Utilities::MPI::max(bound, table.communicator);
    if (!(bound * dt > 1))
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
    // Ten cells is no longer an underestimated acceleration but a flow that
    // has blown up within the step.
    if (!(speed * dt <= 10))
      {
        std::ostringstream moved;
        moved << std::setprecision(3) << speed * dt;
        throw RunFailure(
          "after the pressure solve the grid velocity would carry material "
          "points across " +
          moved.str() + " cells in the step of dt = " +
          Utilities::to_string(dt) + " s (the step was chosen for " +
          Utilities::to_string(shorten_to_cfl) +
          "): the pressure has blown up and the flow is unstable.");
      }
    // v^{n+1} - v^n is linear in dt (gravity, viscous force, and the
    // pressure of (rho / dt) div v*, up to the correction of div v^n).
    const double ratio = shorten_to_cfl / (speed * dt);
    v.zero_out_ghost_values();
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      if (const unsigned int k = mpm.active_dofs()[a];
          mpm.mass.local_element(k) > 0)
        v.local_element(k) =
          mpm.velocity_old.local_element(k) +
          ratio * (v.local_element(k) - mpm.velocity_old.local_element(k));
    grid.local_velocity_constraints.distribute(v);
    v.update_ghost_values();
    ++n_shortened_steps;
    return ratio * dt;
  }

  template class IncompressibleMPM<1>;
  template class IncompressibleMPM<2>;
  template class IncompressibleMPM<3>;
} // namespace impm
