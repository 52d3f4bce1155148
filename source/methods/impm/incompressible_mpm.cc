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
        case TimeStepLimit::shear_wave:
          return "shear wave";
        case TimeStepLimit::maximum:
          return "maximum time step";
        case TimeStepLimit::fixed:
          return "fixed time step";
        case TimeStepLimit::n_limits:
          break;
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
    ImplicitViscosity<dim>::declare_parameters(prm);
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
    implicit_viscosity.parse_parameters(prm);
    prm.leave_subsection();
    // An inviscid fluid has no viscous step to take.
    implicit_viscosity.enabled = implicit_viscosity.enabled && viscous();
    set_internal_force();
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
                                            const Bodies<dim>         &bodies,
                                            const Tensor<1, dim>      &body_force,
                                            CellTable<dim>            &table,
                                            LevelSet<dim> &level_set)
      : table(table)
      , level_set(level_set)
      , grid(grid)
      , points(points)
      , mpm(mpm)
      , fluid(dynamic_cast<const NewtonianFluid<dim> &>(bodies[0]))
      , with_solids(bodies.size() > 1)
      , body_force(body_force)
  {
    for (unsigned int k = 1; k < bodies.size(); ++k)
      solid_shear_wave_speed_2 =
        std::max(solid_shear_wave_speed_2,
                 bodies[k].shear_modulus() / bodies[k].reference_density());
    set_internal_force();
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
  IncompressibleMPM<dim>::set_internal_force()
  {
    // The engine's internal force: the deviatoric stress only, the pressure
    // comes from the Poisson problem (seed 1 eq. 26-27); none at all for an
    // inviscid fluid without solids, nor for the fluid with the implicit
    // viscous step (whose points then carry no deviatoric stress, and whose
    // nodes need no viscous mass floor).
    const bool explicit_viscosity = explicit_viscous_step();
    mpm.internal_force = explicit_viscosity || with_solids ?
                           ExplicitMPM<dim>::InternalForce::deviatoric :
                           ExplicitMPM<dim>::InternalForce::none;
    mpm.viscosity = explicit_viscosity ? fluid.viscosity : 0.;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::update_nodal_fields()
  {
    table.update(grid);
    if (nodal_fields_generation == table.generation && gradient.size() > 0)
      return;
    nodal_fields_generation = table.generation;
    for (Vector *field : {&gradient, &weight, &fluid_node, &velocity_star})
      mpm.add_nodal_field(*field);
    // Not a field of the engine's, which zeroes those at every step: it
    // lasts from step 5 to the next step's viscous solve.
    pressure_velocity.reinit(mpm.mass);
    pressure_velocity_dofs.clear();
    pressure_velocity_current = false;

    if (with_solids)
      mpm.add_nodal_field(nodal_volume);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::update_free_surface()
  {
    update_nodal_fields();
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
  void
  IncompressibleMPM<dim>::solve_for_pressure(const double dt,
                                             const bool   report)
  {
    // laplacian p = (rho / dt) div v* (eq. 28): the projection, with
    // v* = v^n + dt a. Its part (rho / dt) div v^n removes the divergence
    // v^n brought from the last step: the remap's -dt_last grad v : grad
    // v^T (the convective part of the pressure) and what the last
    // correction left (eq. 44-51 is a projection only approximately). Both
    // were made over the last step, dt_last, and dividing them by this
    // step's dt makes the pressure depend on dt: after a short step,
    // several times rho g H. The reported pressure divides them by dt_last:
    // p - (1 - dt / dt_last) q, laplacian q = (rho / dt) div v^n, q = 0 at
    // the surface (p of the forces alone before the first step), a second
    // solve with the same matrix in the steps whose end is written and
    // whose dt is not the last one (doc/incompressible_mpm.md, "The
    // pressure of the increment").
    if (with_solids)
      update_density_ratio();
    laplacian.resize(divergence.size()); // read at the owned fluid cells
    for (const unsigned int c : level_set.owned_region)
      laplacian[c] = fluid.density / dt * divergence[c];
    pressure_problem.timer_output = mpm.timer;
    pressure_problem.solve(table, level_set, laplacian);
    const double dt_last = mpm.previous_dt;
    const double share   = dt_last > 0 ? 1 - dt / dt_last : 1.;
    pressure_of_forces_current = report && share != 0;
    if (!pressure_of_forces_current)
      return;
    divergence_at_centres(mpm.velocity_old, kept_divergence);
    kept_laplacian.resize(divergence.size());
    for (const unsigned int c : level_set.owned_region)
      kept_laplacian[c] = share * fluid.density / dt * kept_divergence[c];
    // q into the reported pressure's vector, which is 0 outside the
    // fluid cells, then p - q.
    if (pressure_of_forces.size() != table.n_cells() ||
        pressure_of_forces_generation != table.generation)
      {
        pressure_of_forces.assign(table.n_cells(), 0.);
        pressure_of_forces_cells.clear();
        pressure_of_forces_generation = table.generation;
      }
    for (const unsigned int c : pressure_of_forces_cells)
      pressure_of_forces[c] = 0;
    pressure_of_forces_cells.clear();
    pressure_problem.solve_residual(table,
                                    level_set,
                                    kept_laplacian,
                                    pressure_of_forces);
    const auto &p = pressure_problem.pressure;
    for (const unsigned int c : level_set.region) // owned and ghost cells
      if (level_set.type[c] == CellType::fluid)
        {
          pressure_of_forces[c] = p[c] - pressure_of_forces[c];
          pressure_of_forces_cells.push_back(c);
        }
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::update_density_ratio()
  {
    // k = rho_fluid / rho_cell with rho_cell = sum m_p / sum V_p: 1 in the
    // fluid, rho_fluid / rho_solid in a solid, between them where a cell
    // holds both (doc/solids_and_fsi.md).
    using Props = ParticleProperties<dim>;
    auto &k     = pressure_problem.density_ratio;
    if (k.size() != table.n_cells() ||
        density_ratio_generation != table.generation)
      {
        k.assign(table.n_cells(), 1.);
        density_ratio_generation = table.generation;
      }
    else // the ghosts are overwritten by the exchange below
      for (const unsigned int c : density_ratio_cells)
        k[c] = 1;
    density_ratio_cells.clear();
    for (const unsigned int c : mpm.occupied_cells())
      {
        double mass = 0, volume = 0;
        for (const auto &point :
             points.handler.particles_in_cell(table.cells[c]))
          {
            mass += point.get_properties()[Props::mass];
            volume += point.get_properties()[Props::volume];
          }
        if (mass > 0 && volume > 0)
          {
            k[c] = fluid.density * volume / mass;
            density_ratio_cells.push_back(c);
          }
      }
    table.exchange_to_ghosts(k);

    // V_I = sum_p N_Ip V_p (Q1, hanging nodes condensed onto their masters
    // as in the P2G of the mass).
    zero_in_region(nodal_volume);
    const unsigned int                   n_dofs = grid.fe.n_dofs_per_cell();
    std::vector<types::global_dof_index> dofs(n_dofs);
    dealii::Vector<double>               local(n_dofs);
    Q1Shape<dim>                         shape;
    for (const unsigned int c : mpm.occupied_cells())
      {
        std::array<double, dim> inverse_h;
        for (unsigned int d = 0; d < dim; ++d)
          inverse_h[d] = 1. / table.extents[c][d];
        local = 0;
        for (const auto &point :
             points.handler.particles_in_cell(table.cells[c]))
          {
            shape.evaluate(point.get_reference_location(), inverse_h);
            const double V = point.get_properties()[Props::volume];
            for (unsigned int v = 0; v < (1u << dim); ++v)
              for (unsigned int d = 0; d < dim; ++d)
                local[grid.local_dof[v][d]] += shape.value[v] * V;
          }
        grid.dof_cell(table.cells[c])->get_dof_indices(dofs);
        grid.hanging_node_constraints.distribute_local_to_global(local,
                                                                 dofs,
                                                                 nodal_volume);
      }
    nodal_volume.compress(VectorOperation::add);
    nodal_volume.update_ghost_values();
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::initialize_pressure(
    const std::function<double()> &first_time_step)
  {
    // The first step's solve for a scene at rest, without the step: the
    // pressure of the forces at t = 0 (the hydrostatic one in a tank), so
    // that the first statistics row and frame have one. The increment
    // v* - v^n = dt a does not depend on dt (the stress is zero before the
    // first G2P, so the viscous mass floor does not act): any dt will do.
    update_nodal_fields();
    update_free_surface();
    mpm.update_active_region(level_set.region);
    if (implicit_viscosity.automatic && viscous())
      {
        implicit_viscosity.choose(first_time_step(),
                                  fluid.viscous_time_step(
                                    smallest_occupied_extent()));
        set_internal_force();
      }
    mpm.particle_to_grid(/*forces=*/true);
    mpm.mass.update_ghost_values();
    const double dt = 1;
    mpm.update_grid(dt, 0., advected_surface ? nullptr : &velocity_star);
    if (advected_surface)
      extrapolate_velocity(false);
    divergence_at_centres(advected_surface ? mpm.velocity_new : velocity_star,
                          divergence);
    solve_for_pressure(dt, /*report=*/true); // no last step: the forces alone
    if (incremental_pressure_correction())
      {
        // The first viscous solve's predictor: this pressure's gradient (a
        // tank at rest is then at rest from the first step on).
        pressure_velocity_of_cell_pressure();
      }
    // The first step starts as it did without this solve: from a zero
    // pressure and a new hierarchy.
    for (const unsigned int c : level_set.region)
      pressure_problem.pressure[c] = 0;
    pressure_problem.reset_preconditioner();
    // The points show it, as after a step (sigma = s - p I, s = 0 here).
    using Props = ParticleProperties<dim>;
    for (const unsigned int c : mpm.occupied_cells())
      {
        SymmetricTensor<2, dim> sigma;
        const double p = level_set.type[c] == CellType::fluid ?
                           pressure_of_forces[c] :
                           0.;
        for (unsigned int d = 0; d < dim; ++d)
          sigma[d][d] = -p;
        for (auto &point : points.handler.particles_in_cell(table.cells[c]))
          write_symmetric_tensor(sigma,
                                 &point.get_properties()[Props::stress]);
      }
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::store_pressure_velocity()
  {
    for (const unsigned int k : pressure_velocity_dofs)
      pressure_velocity.local_element(k) = 0;
    pressure_velocity_dofs.assign(mpm.active_dofs().begin(),
                                  mpm.active_dofs().begin() +
                                    mpm.n_active_owned);
    for (const unsigned int k : pressure_velocity_dofs)
      pressure_velocity.local_element(k) =
        -gradient.local_element(k) / fluid.density;
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::pressure_velocity_of_cell_pressure()
  {
    // A resumed run has read the owned cells' pressure only.
    table.exchange_to_ghosts(pressure_problem.pressure);
    nodal_pressure_gradient(gradient);
    store_pressure_velocity();
    mark_fluid_nodes();
    extrapolate_pressure_velocity();
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::extrapolate_pressure_velocity()
  {
    // The air nodes next to the surface take the fluid's, as the velocity
    // does (section 4.4): a gradient that fell to 0 there would be a shear
    // at the surface for the viscous operator.
    pressure_velocity.update_ghost_values();
    extrapolate(pressure_velocity, true);
    pressure_velocity_current = true;
  }

  template <int dim>
  double
  IncompressibleMPM<dim>::step(const std::function<double()> &choose_time_step,
                               const double                   time)
  {
    Timer timer;
    update_nodal_fields();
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
    // The advected level set runs on uniform grids (no hanging nodes), and
    // extrapolates v* itself below.
    mpm.update_grid(dt, time, advected_surface ? nullptr : &velocity_star);
    transfer_time += timer.wall_time();
    if (implicit_viscosity.enabled)
      {
        PhaseTimer phase(mpm.timer, "viscous step");
        // Incremental pressure correction (doc/incompressible_mpm.md, "The
        // implicit viscous step"): the viscous operator acts on v_e with
        // the last pressure's gradient applied, -dt / rho grad p^n, so that
        // a flow in balance (a viscous tank at rest, a channel's Poiseuille
        // profile) is not changed by the split into a viscous step without
        // pressure and a projection.
        if (incremental_pressure_correction() && !pressure_velocity_current)
          pressure_velocity_of_cell_pressure(); // a new grid or checkpoint
        implicit_viscosity.solve(grid,
                                 table,
                                 points,
                                 mpm.occupied_cells(),
                                 level_set.owned_region,
                                 mpm.local_cell_dofs(),
                                 mpm.active_dofs(),
                                 mpm.n_active_owned,
                                 mpm.mass,
                                 fluid.viscosity,
                                 dt,
                                 mpm.velocity_new,
                                 advected_surface ? nullptr : &velocity_star,
                                 incremental_pressure_correction()
                                   ? &pressure_velocity
                                   : nullptr);
      }

    // 4: the pressure Poisson problem, laplacian p = (rho / dt) div v*.
    timer.restart();
    std::optional<PhaseTimer> phase;
    phase.emplace(mpm.timer, "pressure gradient");
    if (advected_surface) // fluid cells may have nodes without material
      extrapolate_velocity(false);
    // A hanging node beside a wall reads its masters' v* from before the
    // wall's condition: the wall's zero holds on the wall, it is not a ramp
    // across the coarse neighbour (doc/incompressible_mpm.md, "Hanging
    // nodes beside a wall").
    divergence_at_centres(advected_surface ? mpm.velocity_new : velocity_star,
                          divergence);
    phase.reset(); // the solves have their own phases
    solve_for_pressure(dt, report_pressure);
    phase.emplace(mpm.timer, "pressure gradient");

    // 5: v = v* - dt / rho grad p at the nodes with mass (eq. 25).
    nodal_pressure_gradient(gradient);
    if (incremental_pressure_correction()) // for the next viscous solve
      store_pressure_velocity();
    // With solids the node's own density: v = v* - dt V_I / m_I grad p,
    // so that the pressure's force on the nodes, -V_I grad p, is the same
    // for the fluid and the solid (doc/solids_and_fsi.md).
    Vector      &v     = mpm.velocity_new;
    const double scale = dt / fluid.density;
    for (unsigned int a = 0; a < mpm.n_active_owned; ++a)
      if (const unsigned int k = mpm.active_dofs()[a];
          mpm.mass.local_element(k) > 0)
        v.local_element(k) -=
          (with_solids ?
             dt * nodal_volume.local_element(k) / mpm.mass.local_element(k) :
             scale) *
          gradient.local_element(k);
    grid.local_velocity_constraints.distribute_and_import(v);
    double dt_taken = shorten_step(dt);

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
      if (incremental_pressure_correction())
        extrapolate_pressure_velocity(); // from the same fluid nodes
      dt_taken = shorten_path(dt_taken);
      // Each shortening returns a step below the one it was given.
      if (dt_taken != dt)
        ++n_shortened_steps;
      grid_to_particles(dt_taken);
    }
    {
      // G2P located the points that stayed in their cells.
      PhaseTimer phase(mpm.timer, "sort");
      points.relocate(grid, table, time + dt_taken, mpm.leaving);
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
    const Vector &v    = mpm.velocity_new;
    const auto   &dofs = mpm.local_cell_dofs();
    centre_velocity.resize(table.n_cells());
    for (const unsigned int c : table.owned_cells)
      {
        Tensor<1, dim> u;
        for (unsigned int vertex = 0; vertex < (1u << dim); ++vertex)
          for (unsigned int d = 0; d < dim; ++d)
            u[d] += v.local_element(dofs[c][vertex * dim + d]);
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
    // The ghosts' particle-built phi sees only this rank's points: the
    // owners' values, for the next advection's differences.
    table.exchange_to_ghosts(level_set.phi);
    if (++n_advections % reinitialization_interval == 0)
      advected.reinitialize(table, level_set.phi, reinitialization_iterations);
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      level_set.type[c] =
        level_set.phi[c] < 0 ? CellType::fluid : CellType::air;
    level_set_time += timer.wall_time();
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::save(SavedState &state) const
  {
    state.set("largest_acceleration", largest_acceleration);
    state.set("divergence_ratio_max", divergence_ratio_max);
    state.set("divergence_ratio_sum", divergence_ratio_sum);
    state.set("last_divergence_ratio", last_divergence_ratio);
    state.set("n_divergence_ratios", n_divergence_ratios);
    state.set("n_shortened_steps", n_shortened_steps);
    state.set("surface_initialized", surface_initialized);
    state.set("n_advections", n_advections);
    state.set("level_set_time", level_set_time);
    state.set("pressure_time", pressure_time);
    state.set("transfer_time", transfer_time);
    pressure_problem.save(state);
    implicit_viscosity.save(state);
  }

  template <int dim>
  void
  IncompressibleMPM<dim>::load(const SavedState &state)
  {
    largest_acceleration  = state.get("largest_acceleration");
    divergence_ratio_max  = state.get("divergence_ratio_max");
    divergence_ratio_sum  = state.get("divergence_ratio_sum");
    last_divergence_ratio = state.get("last_divergence_ratio");
    // Counts: whole, >= 0 and within an unsigned int (doc/checkpoint.md).
    const unsigned int most = std::numeric_limits<unsigned int>::max();
    n_divergence_ratios = state.get_count("n_divergence_ratios", most);
    n_shortened_steps   = state.get_count("n_shortened_steps", most);
    surface_initialized = state.get_count("surface_initialized", 1) != 0;
    n_advections        = state.get_count("n_advections", most);
    level_set_time        = state.get("level_set_time");
    pressure_time         = state.get("pressure_time");
    transfer_time         = state.get("transfer_time");
    pressure_problem.load(state);
    implicit_viscosity.load(state); // automatic: the choice made at t = 0
    set_internal_force();
  }

  template class IncompressibleMPM<1>;
  template class IncompressibleMPM<2>;
  template class IncompressibleMPM<3>;
} // namespace impm
