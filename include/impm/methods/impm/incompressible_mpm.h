#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/tensor.h>

#include <impm/free_surface/advected_level_set.h>
#include <impm/grid/cell_table.h>
#include <impm/free_surface/curvature.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/methods/impm/hourglass_damping.h>
#include <impm/methods/impm/implicit_viscosity.h>
#include <impm/free_surface/level_set.h>
#include <impm/materials/bodies.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/methods/impm/pressure_poisson_problem.h>

#include <functional>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// Which limit set the iMPM time step.
  enum class TimeStepLimit
  {
    advection, ///< a point moves CFL cells at most
    viscosity, ///< the explicit viscous limit
    capillary,  ///< the capillary limit of surface tension
    maximum,    ///< Time stepping/Maximum time step
    fixed,      ///< Time stepping/Fixed time step
    shear_wave, ///< the shear wave of a solid body (last: checkpoints
                ///< store the counts in this order)
    n_limits
  };

  std::string
  time_step_limit_name(TimeStepLimit limit);

  /**
   * One step of the incompressible MPM, in the order of seed 1 section 6:
   *
   * 1. P2G of mass and momentum (ExplicitMPM::particle_to_grid);
   * 2. v* = v + dt / m (f_ext + f_int,s) (eq. 26-27) with the velocity
   *    conditions; the deviatoric internal force only when the viscosity is
   *    not 0, of the last step's stress or, with `Viscous step = implicit`,
   *    of v* itself (ImplicitViscosity);
   * 3. the level set and the cell types (LevelSet);
   * 4. the pressure Poisson problem with the right-hand side
   *    (rho / dt) div v* at the cell centres from the nodal v* (eq. 28-29)
   *    and, with surface tension, p_fs = gamma kappa at the surface
   *    crossings (eq. 42-43, Curvature; the deviatoric part s_nn of eq. 43
   *    drops out by the velocity extrapolation of step 7, section 4.4);
   * 5. v = v* - dt / rho grad p at the nodes (eq. 25), grad p from the
   *    face-centred differences with the fluid weights beta / w and the ghost
   *    pressures of the free surface (eq. 44-51, with the same p_fs);
   *    velocity conditions;
   * 6. hourglass damping (eq. 53);
   * 7. constant extrapolation of the velocity to the nodes without mass next
   *    to the material (section 4.4), the PIC/FLIP blend of the particle
   *    velocity (eq. 54-55) and the positions by RK3-TVD in the grid velocity
   *    (section 6, step 8); the deviatoric stress s = 2 mu dev(D) from the
   *    new grid velocity (eq. 24);
   * 8. the sort into cells.
   *
   * The particles store sigma = s - p I (p of their cell) for output; only s
   * enters the internal force.
   */
  template <int dim>
  class IncompressibleMPM
  {
  public:
    using Vector = LinearAlgebra::distributed::Vector<double>;

    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm);

    /// The cell table and level set belong to the caller, which also uses
    /// them for output. Body 0 of @p bodies is the fluid, the others are
    /// solids in it (doc/solids_and_fsi.md).
    IncompressibleMPM(const BackgroundGrid<dim> &grid,
                      MaterialPoints<dim>       &points,
                      ExplicitMPM<dim>          &mpm,
                      const Bodies<dim>         &bodies,
                      const Tensor<1, dim>      &body_force,
                      CellTable<dim>            &table,
                      LevelSet<dim>             &level_set);

    /// One step from @p time; dt = choose_time_step() after the P2G.
    double
    step(const std::function<double()> &choose_time_step, const double time);

    /// The pressure of the scene at t = 0 (the first step's solve, without
    /// the step), into reported_pressure() and the points' stress; first,
    /// with `Viscous step = automatic`, the choice of the viscous step from
    /// @p first_time_step() (the run's step at t = 0 without the viscous
    /// limit).
    void
    initialize_pressure(const std::function<double()> &first_time_step);

    /**
     * The cell pressure the run reports (cells, probes, the points' stress,
     * statistics): after a step that ends in an output (`report_pressure`)
     * with another dt than the last, laplacian p = rho div a + (rho /
     * dt_last) div v^n, which does not depend on dt (before the first step,
     * the forces' alone); otherwise (between outputs, after a change of the
     * grid) the projection's pressure of eq. 28, laplacian p = (rho / dt)
     * div v*, the same when dt = dt_last (doc/incompressible_mpm.md, "The
     * pressure of the increment").
     */
    const std::vector<double> &
    reported_pressure() const
    {
      return pressure_of_forces_generation == table.generation &&
                 pressure_of_forces_current ?
               pressure_of_forces :
               pressure_problem.pressure;
    }
    /// Set before each step's solve: whether the step ends in an output.
    bool report_pressure = false;

    /**
     * The largest step with CFL number @p cfl: the smaller of the advective
     * limit (a point at speed v accelerating with a moves at most cfl
     * cells: v dt + a dt^2 / 2 = cfl h, per cell with material; a = the
     * last step's largest point acceleration, at least |g|) and cfl times
     * the capillary limit and, with @p viscous_limit, the explicit viscous
     * one; capped at @p maximum. @p limit says which.
     */
    double
    stable_time_step(const double   cfl,
                     const double   maximum,
                     const bool     viscous_limit,
                     TimeStepLimit &limit);

    /// Whether the fluid has a viscosity (a viscous step to take).
    bool
    viscous() const
    {
      return fluid.viscosity > 0;
    }
    /// Whether the viscous force is the engine's explicit deviatoric stress.
    bool
    explicit_viscous_step() const
    {
      return viscous() && !implicit_viscosity.enabled;
    }

    /// The next implicit viscous solve builds pressure_velocity from the
    /// cell pressure (after a checkpoint, as a resumed run must).
    void
    reset_pressure_velocity()
    {
      pressure_velocity_current = false;
    }

    /// The nodal pressure gradient of eq. 44-51 from `pressure_problem`'s
    /// pressure and the level set into @p gradient (ghosted, one entry per
    /// velocity dof; 0 where no face contributes).
    void
    nodal_pressure_gradient(Vector &gradient);

    /// The divergence of the nodal field @p v at the centres of the fluid
    /// cells (eq. 29), 0 at the other cells of the owned region; entries
    /// outside it are not set.
    void
    divergence_at_centres(const Vector &v, std::vector<double> &divergence);

    /// If the corrected grid velocity at the points would carry them across
    /// more than a cell in @p dt (the first step of a dam break: the corner
    /// accelerates at several g, beyond the predicted a), the step is
    /// shortened so that they cross min(`shorten_to_cfl`, 1) cells and the
    /// velocity increment scaled with it; returns the step taken.
    double
    shorten_step(const double dt);
    /// After the hourglass damping and the extrapolation, just before G2P:
    /// if a point's RK3 path in the final grid velocity would cross more
    /// than a cell in @p dt (its stages see the velocity a cell on, which
    /// shorten_step() does not), the step and the increment are shortened
    /// the same way and the velocity extrapolated anew; returns the step
    /// taken.
    double
    shorten_path(const double dt);
    /// A bound of the cells any point or RK3 stage moves per second in the
    /// present grid velocity (collective).
    double
    crossing_bound() const;
    /// The smallest edge of the cells with points, over all ranks
    /// (collective).
    double
    smallest_occupied_extent() const;
    /// The implicit viscous step's predictor is the last pressure's
    /// gradient (not with solids: doc/incompressible_mpm.md, "The implicit
    /// viscous step").
    bool
    incremental_pressure_correction() const
    {
      return implicit_viscosity.enabled && !with_solids;
    }
    /// Throws RunFailure when @p cells, the cells points would cross in
    /// @p dt, says that the pressure has blown up.
    void
    check_not_blown_up(const double cells, const double dt) const;
    /// v^{n+1} <- v^n + @p ratio (v^{n+1} - v^n) at the nodes with mass.
    void
    scale_increment(const double ratio);
    /// The CFL number of the adaptive step; 0 with a fixed step (never
    /// shortened).
    double       shorten_to_cfl    = 0;
    unsigned int n_shortened_steps = 0;

    /// `Free surface = advected level set`: phi is built from the points
    /// once, then advanced by eq. 35 at the end of every step and
    /// reinitialised (eq. 36, `reinitialization_iterations` iterations)
    /// every `reinitialization_interval` steps: each reinitialisation moves
    /// the surface by O(h^2), so doing it every step drifts by a cell per
    /// revolution (tests/advected_level_set).
    bool                          advected_surface            = false;
    static constexpr unsigned int reinitialization_iterations = 2;
    static constexpr unsigned int reinitialization_interval   = 5;

    /// Brings the cell table, the dof cache and the level set up to date.
    void
    update_free_surface();

    CellTable<dim>             &table;
    LevelSet<dim>              &level_set;
    PressurePoissonProblem<dim> pressure_problem;
    HourglassDamping<dim>       hourglass;
    ImplicitViscosity<dim>      implicit_viscosity;
    /// The mean curvature of the surface; computed only with surface
    /// tension.
    Curvature<dim> curvature;
    double         pic_fraction = 0.03;

    /// The largest point acceleration |sum N (v^{n+1} - v^n)| / dt of the
    /// last step (0 before the first).
    double largest_acceleration = 0;

    /// |div v^{n+1}| / |div v*| (L2 over the interior fluid cells, eq. 29
    /// at the centres) per step: the nodal pressure gradient of eq. 44-51 is
    /// not the adjoint of the cell-centred divergence, so the corrected
    /// field is not exactly divergence free; largest and mean.
    double       divergence_ratio_max = 0, divergence_ratio_sum = 0;
    double       last_divergence_ratio = 0;
    unsigned int n_divergence_ratios   = 0;

    /// Wall seconds per part of the step (this rank).
    double level_set_time = 0, pressure_time = 0, transfer_time = 0;

    /// The scalars a resumed run needs, by name, with the pressure
    /// problem's (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

  private:
    /// The advected surface: eq. 35 with the new grid velocity over @p dt,
    /// reinitialisation, cell types.
    void
                                advect_free_surface(const double dt);
    AdvectedLevelSet<dim>       advected;
    LevelSet<dim>               particle_surface;
    bool                        surface_initialized = false;
    unsigned int                n_advections        = 0;
    std::vector<Tensor<1, dim>> centre_velocity;

    /// Constant extrapolation of velocity_new from the fluid nodes into the
    /// air nodes next to them (if @p into_air), then into the nodes without
    /// mass next to nodes with mass (one layer each).
    void
    extrapolate_velocity(const bool into_air);
    /// fluid_node: 1 at the vertices of fluid cells.
    void
    mark_fluid_nodes();
    /// The passes of extrapolate_velocity() on @p field (ghosted), from the
    /// nodes mark_fluid_nodes() marked.
    void
    extrapolate(Vector &field, const bool into_air);
    /// pressure_velocity = -gradient / rho at the owned active dofs (0 at
    /// those of the last call).
    void
    store_pressure_velocity();
    /// pressure_velocity from the fluid nodes into the air nodes next to
    /// them; it is then current for the next viscous solve.
    void
    extrapolate_pressure_velocity();
    /// pressure_velocity from the cell pressure on the present surface (at
    /// t = 0, after a change of the grid or a checkpoint).
    void
    pressure_velocity_of_cell_pressure();
    /// PIC/FLIP, RK3-TVD and the stress update.
    void
    grid_to_particles(const double dt);
    /// The step's solve from `divergence` (div v*), and with @p report the
    /// reported pressure from a second one (div v^n).
    void
    solve_for_pressure(const double dt, const bool report);
    std::vector<double>       pressure_of_forces;
    std::vector<unsigned int> pressure_of_forces_cells;
    unsigned int              pressure_of_forces_generation = ~0u;
    bool                      pressure_of_forces_current    = false;
    /// The grid velocity at @p x, found in cell @p c or a vertex neighbour.
    Tensor<1, dim>
    velocity_at(const unsigned int c, const Point<dim> &x) const;
    /// RK3-TVD in the frozen new grid velocity from @p x0 in cell @p c, whose
    /// grid velocity there is @p v0 (seed 1 eq. 56-58): the point's new
    /// position before the walls hold it.
    Point<dim>
    rk3_position(const unsigned int    c,
                 const Point<dim>     &x0,
                 const Tensor<1, dim> &v0,
                 const double          dt) const;
    /// The cell table for the present grid, and this class's nodal
    /// vectors sized alike and registered with the engine (once per grid).
    void
    update_nodal_fields();
    /// The engine's internal force and viscous mass floor for the fluid's
    /// viscosity, the solids and the viscous step.
    void
    set_internal_force();

    const BackgroundGrid<dim> &grid;
    MaterialPoints<dim>       &points;
    ExplicitMPM<dim>          &mpm;
    const NewtonianFluid<dim> &fluid;
    /// Solid bodies in the fluid (bodies after body 0): their points carry
    /// the deviatoric stress of their model, the projection makes them
    /// incompressible with the fluid, and the Poisson problem takes the
    /// density of each cell (doc/solids_and_fsi.md).
    const bool with_solids;
    /// The largest mu / rho_0 of the solids: their shear wave's c^2.
    double solid_shear_wave_speed_2 = 0;
    /// With solids: the last stable_time_step()'s step without the shear
    /// wave's limit (0 with a fixed step). Where the shear wave sets a
    /// shorter step, the PIC fraction is scaled by dt / fluid_time_step:
    /// the blend smooths the velocity by a share chi per step, a viscosity
    /// of about chi h^2 / dt, which the solid's shorter step would raise
    /// many times (doc/solids_and_fsi.md).
    double fluid_time_step = 0;
    /// k = rho_fluid / rho of the cells (PressurePoissonProblem::
    /// density_ratio) from the points' mass and volume, and the nodal
    /// volume V_I = sum_p N_Ip V_p.
    void
    update_density_ratio();
    /// The owned cells whose k update_density_ratio() set (reset to 1 at
    /// the next call: no pass over all cells per step), for the table of
    /// density_ratio_generation.
    std::vector<unsigned int> density_ratio_cells;
    unsigned int              density_ratio_generation = ~0u;
    /// With solids: V_I, each component alike; the correction is then
    /// v = v* - dt V_I / m_I grad p (the nodal density m_I / V_I).
    Vector nodal_volume;
    /// The body force per unit mass, updated before each step (BodyForce).
    const Tensor<1, dim>      &body_force;

    unsigned int        nodal_fields_generation = 0;
    /// div v* and div v^n at the cell centres (eq. 29), and the right-hand
    /// sides of the two solves of a step.
    std::vector<double> divergence, kept_divergence, laplacian,
      kept_laplacian;
    Vector              gradient, weight, fluid_node;
    /// v* with the hanging nodes beside a wall interpolated from their
    /// masters before the walls' conditions: the divergence's input.
    Vector velocity_star;
    /// The implicit viscous step's -grad p^n / rho of the last step's
    /// pressure and surface at the nodes with mass, extrapolated into the
    /// air nodes next to the surface; current until the grid changes or a
    /// checkpoint is written (the next viscous solve then builds it from
    /// the cell pressure, in the run that resumes as in the one that goes
    /// on).
    Vector                    pressure_velocity;
    std::vector<unsigned int> pressure_velocity_dofs;
    bool                      pressure_velocity_current = false;

    /// Zeroes @p field (a field of mpm.add_nodal_field(), so zero outside the
    /// active region already) on the region and on the ghost entries.
    void
    zero_in_region(Vector &field) const
    {
      for (const unsigned int i : mpm.active_dofs())
        field.local_element(i) = 0;
      field.zero_out_ghost_values();
    }
  };
} // namespace impm
