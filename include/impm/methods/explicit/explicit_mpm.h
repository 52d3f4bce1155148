#pragma once

#include <deal.II/base/tensor.h>
#include <deal.II/base/timer.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/grid/background_grid.h>
#include <impm/critical_time_step/critical_time_step.h>
#include <impm/particles/gimp.h>
#include <impm/materials/bodies.h>
#include <impm/materials/hyperelastic.h>
#include <impm/materials/linear_elastic.h>
#include <impm/particles/material_points.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/methods/explicit/multi_velocity_contact.h>

#include <cmath>
#include <functional>

namespace impm
{
  using namespace dealii;

  /// What a grid-to-point pass reads of a nodal velocity field v at one
  /// point p (ExplicitMPM::for_each_point()), valid during the point's
  /// update.
  template <int dim>
  struct PointGridValues
  {
    /// sum_I N_Ip v_I: the velocity the point moves with (seed 2 eq. 9).
    const Tensor<1, dim> &velocity;
    /// sum_I N_Ip (v_I - v_I^old): the FLIP increment (seed 1 eq. 16).
    const Tensor<1, dim> &increment;
    /// sum_I v_I (x) grad N_Ip: the velocity gradient (seed 2 eq. 27).
    const Tensor<2, dim> &gradient;
  };

  /**
   * The explicit MPM step of seed 2 section 2 (and seed 1 section 2); in the
   * update-stress-last scheme (USL):
   *
   * 1. P2G: lumped nodal mass m_I (eq. 6), momentum, internal force (eq. 7)
   *    and external (gravity) force (eq. 8), condensed onto the master nodes
   *    of hanging nodes;
   * 2. grid update: v^{n+1/2} = v^{n-1/2} + dt f / m (eq. 10) at nodes with
   *    mass; nodes with zero mass are skipped; velocity conditions and hanging
   *    node values from the constraints;
   * 3. G2P: particle velocity by the FLIP increment, position by the new grid
   *    velocity (eq. 9), and USL: strain rate from the new grid velocity,
   *    stress by the rate form (eq. 27-28), volume by the volumetric strain.
   *
   * USF updates the stress before step 2 from the P2G velocity p/m; MUSL
   * after step 3 from the velocity of the remapped particle momentum.
   *
   * The nodal fields live in the FE_Q(1)^dim DoFHandler of the grid; the
   * mass is stored once per component so that all fields share one layout.
   */
  template <int dim>
  class ExplicitMPM
  {
  public:
    using Vector            = LinearAlgebra::distributed::Vector<double>;
    using particle_iterator = typename MaterialPoints<dim>::particle_iterator;

    ExplicitMPM(const BackgroundGrid<dim> &grid,
                CellTable<dim>            &cells,
                MaterialPoints<dim>       &points,
                const Bodies<dim>         &bodies,
                const Tensor<1, dim>      &body_force);

    /// Sizes the nodal vectors after the grid's dofs were (re)distributed.
    void
    reinit_nodal_fields();

    /**
     * Before a step's first P2G: the cells that hold points (the particle
     * loops visit these only) and the nodal entries the step may touch: the
     * vertices of the locally owned cells among @p node_cells (the cells
     * with points when empty), with the masters of their hanging nodes;
     * with GIMP, whose weights reach beyond a point's cell, every entry.
     * The entries of the last region that are not in this one are zeroed
     * in every vector of nodal_fields, so that these vectors are zero
     * outside the region and the grid loops visit the region only: empty
     * space around a scene costs nothing per step (doc/performance.md).
     */
    void
    update_active_region(const std::vector<unsigned int> &node_cells = {});

    /// After the points moved (the sort): the cells with points anew, and
    /// their nodal entries added to the region, for a P2G of the present
    /// state (the output's). Nothing is zeroed; the next
    /// update_active_region() zeroes all of it.
    void
    extend_active_region();

    /// The owned cells with points (CellTable indices, increasing), from
    /// the last update_active_region().
    const std::vector<unsigned int> &
    occupied_cells() const
    {
      return occupied;
    }

    /// The cell table the engine works on.
    const CellTable<dim> &
    cell_table() const
    {
      return cells;
    }

    /// Per cell of cell_table(): its nodal entries as indices into the
    /// nodal vectors' local storage, vertex-major ([vertex * dim +
    /// component]); owned and ghost cells, invalid for artificial ones.
    const std::vector<std::array<unsigned int, (1u << dim) * dim>> &
    local_cell_dofs() const
    {
      return cell_dofs;
    }

    /// The region's nodal entries as indices into the vectors' local
    /// storage: the locally owned ones first, n_active_owned of them, then
    /// ghost ones.
    const std::vector<unsigned int> &
    active_dofs() const
    {
      return active;
    }
    unsigned int n_active_owned = 0;

    /// Sizes @p field like the engine's nodal vectors, zero, and keeps it
    /// zero outside the active region from then on, until the next
    /// reinit_nodal_fields(): a method's own nodal vectors.
    void
    add_nodal_field(Vector &field);

    /// Mass, momentum and (with @p forces) internal and external force,
    /// over the cells of the last update_active_region() or
    /// extend_active_region(); with @p collect_time_step_sums also the sums
    /// of time_step_sums.
    void
    particle_to_grid(const bool forces                 = true,
                     const bool collect_time_step_sums = false);

    /// Throws RunFailure when a nodal velocity is not finite. With
    /// @p wall_free_hanging also that velocity before the walls'
    /// conditions, with its hanging nodes interpolated from their masters'
    /// values: iMPM's divergence applies the walls per cell face
    /// (doc/incompressible_mpm.md, "Walls in the projection").
    void
    update_grid(const double dt,
                const double time,
                Vector      *wall_free_hanging = nullptr);

    /// The flags of for_each_point(): which of PointGridValues to compute.
    struct GridValues
    {
      static constexpr unsigned int value     = 1;
      static constexpr unsigned int increment = 2;
      static constexpr unsigned int gradient  = 4;
      /// The gradients in the moved cells of the moving mesh (needs
      /// moving_mesh_started; a flag so that the other passes carry no
      /// mapping code in their loops).
      static constexpr unsigned int moved_cell = 8;
    };

    /**
     * The one grid-to-point loop of every method (the explicit G2P and
     * stress update, iMPM's G2P): for each point of the occupied cells,
     * the values @p what selects of @p velocity at the point, the
     * increment against @p previous_velocity, with the cell's Q1 functions
     * (mapped to the moved cell with GridValues::moved_cell) or the uGIMP
     * weights: the one place that chooses between them. Then
     * @p update(c, particle_iterator, values). Defined in
     * explicit_mpm.templates.h: each caller's update is inlined, and the
     * flags are constants, so the loops stay vectorized.
     */
    template <unsigned int what, typename PointUpdate>
    void
    for_each_point(const Vector &velocity,
                   const Vector *previous_velocity,
                   PointUpdate &&update) const;

    /// FLIP velocity increment and position update in the new grid
    /// velocity; with @p with_stress (USL) also the stress update from it,
    /// in the same pass. With @p locate (the step's last pass) the points
    /// also get their new reference locations, and those that left their
    /// cells are collected in `leaving`.
    void
    grid_to_particles(const double dt,
                      const bool   with_stress = false,
                      const bool   locate      = false);

    /// The points that left their cells in the step's last particle pass,
    /// which sets the reference locations of the others (the sort); step()
    /// empties it first.
    std::vector<particle_iterator> leaving;

    /// The points whose volume became non-positive or non-finite.
    struct InvertedVolumes
    {
      unsigned int          n     = 0;
      types::particle_index first = 0;
    };

    /// Strain, stress and volume of one point with @p properties from the
    /// velocity gradient @p L over @p dt, by the model of its body; an
    /// inverted volume is counted in @p inverted. iMPM updates its solid
    /// points with it (doc/solids_and_fsi.md).
    void
    update_point_stress(double                     *properties,
                        const Tensor<2, dim>       &L,
                        const double                dt,
                        const types::particle_index id,
                        InvertedVolumes            &inverted) const;

    /// A RunFailure naming the first inverted point, if there is one on
    /// any rank. Collective.
    void
    check_volumes(const InvertedVolumes &inverted, const double dt) const;

    /// Strain, stress and volume of the particles from @p grid_velocity
    /// (seed 2 eq. 27-28), with the shape functions of the step's start.
    void
    update_stress(const Vector &grid_velocity,
                  const double  dt,
                  const bool    locate = false);

    /// velocity_stress = (P2G momentum) / m with the velocity conditions:
    /// the grid velocity of USF (before the update) and MUSL (after it).
    void
    grid_velocity_from_momentum();

    /**
     * One full step of the scheme from t^n, ending with the sort into
     * cells; dt = @p choose_time_step(), called after the first P2G pass,
     * is returned. Leapfrog with the half-step bookkeeping of seed 2
     * eq. 9-10: positions advance by dt = Delta t^{n+1/2}, velocities by
     * Delta t^n = (Delta t^{n-1/2} + Delta t^{n+1/2}) / 2, so a time step
     * that changes from step to step keeps second order and stability; the
     * first step uses dt for both.
     */
    double
    step(const StressUpdateScheme       scheme,
         const std::function<double()> &choose_time_step,
         const double                   time);

    /// When set, the step's first P2G pass collects this formula's per-cell
    /// sums, and @p choose_time_step of step() is called right after it.
    const CriticalTimeStep<dim> *time_step_sums = nullptr;

    /// What of the particle stress enters the internal force (eq. 7 of
    /// seed 2, eq. 14 and 27 of seed 1): all of it, its deviator only
    /// (iMPM, where the pressure comes from the Poisson problem), or
    /// nothing (an inviscid iMPM fluid: no stress pass at all).
    enum class InternalForce
    {
      full,
      deviatoric,
      none
    };
    InternalForce internal_force = InternalForce::full;

    /// iMPM with InternalForce::deviatoric: the viscosity mu. P2G then also
    /// collects the diagonal C_ii = sum_p 2 mu V_p |grad N_ip|^2 of the
    /// viscous damping matrix, and the grid update floors a node's mass at
    /// 4 dt C_ii: a node that holds little mass (a point near the far side
    /// of a cell) would otherwise take an explicit viscous acceleration
    /// beyond its own stability limit (dt times the row sum of |C|, up to
    /// about 8 C_ii, over m must stay below 2), which the viscous time step
    /// rho h^2 / (2 dim mu) assumes away (seed 2's small-mass problem, for
    /// viscosity).
    double viscosity = 0;

    /// Method = explicit: the mass-proportional damping coefficient c
    /// (1/s). The grid update solves m dv/dt = f - c m v backward Euler in
    /// the damping, v_new = (v_old + dt f / m) / (1 + c dt): stable for any
    /// c dt, and a static state (f = 0, v = 0) is unchanged by it
    /// (doc/solids_and_fsi.md, "Turek & Hron CSM1"). G2P damps each point's
    /// own velocity the same way, (v_p + dt sum_I N_Ip f_I / m_I) /
    /// (1 + c dt): the FLIP increment of the damped grid velocity alone
    /// would leave the part of v_p that the grid does not represent
    /// undamped (measured: the CSM1 beam kept 0.9 mJ of it, 16 mm/s).
    double mass_damping = 0;

    /// The run's per-phase timer (P2G, grid update, stress update, G2P,
    /// sort); none when null.
    TimerOutput *timer = nullptr;

    /// Interpolation = GIMP: when set, every transfer uses the uGIMP
    /// weights (seed 1 eq. 8, 10) instead of the cell's Q1 functions.
    const GIMPInterpolation<dim> *gimp = nullptr;

    /// uGIMP's constant half-length of a point with @p properties: half
    /// the edge of its initial domain, (m / rho_0)^(1/dim) / 2, rho_0 its
    /// body's.
    double
    gimp_half_length(const ArrayView<const double> &properties) const
    {
      const unsigned int body =
        body_models.size() == 1 ? 0 : Bodies<dim>::body_of(properties.data());
      return 0.5 * std::pow(properties[ParticleProperties<dim>::mass] /
                              body_models[body].reference_density,
                            1. / dim);
    }

    /// The GIMP weights of @p particle in cell @p c (of the CellTable
    /// numbering, the active cell index); valid until the next call.
    const typename GIMPInterpolation<dim>::Weights &
    evaluate_gimp(const unsigned int                      c,
                  const Particles::ParticleAccessor<dim> &particle) const
    {
      gimp->evaluate(
        c,
        particle.get_location(),
        gimp_half_length(particle.get_properties()),
        gimp_weights);
      return gimp_weights;
    }

    /// Bodies/Contact = multi-velocity: when set, each body has its own
    /// nodal fields; the step maps, updates and reads them body by body,
    /// with the contact's correction of the velocities in between, and
    /// leaves the sums (mass, centre-of-mass velocity) in the vectors below
    /// for the output.
    const MultiVelocityContact<dim> *contact = nullptr;

    /// Delta t^{n-1/2}: the previous step's dt (0 before the first step).
    double previous_dt = 0;

    /// Moving mesh: the nodal displacement u_I of the grid, and whether
    /// the grid has started moving (then every gradient is taken in the
    /// moved cells).
    Vector displacement;
    Vector mesh_velocity;
    bool   moving_mesh_started = false;

    Vector mass;
    Vector momentum;
    Vector force;
    Vector viscous_diagonal;
    Vector velocity_old;
    Vector velocity_new;
    /// USF/MUSL: the grid velocity the stress is updated from.
    Vector velocity_stress;
    /// With contact: sum_p m_p grad N_Ip (component a of the gradient in
    /// component a's entry), the bodies' normals; empty without.
    Vector mass_gradient;
    /// With contact: each node's share of the grid, int N_I dx, with
    /// hanging nodes condensed onto their masters as in P2G.
    Vector node_volume;

  private:
    static constexpr unsigned int n_vertices =
      GeometryInfo<dim>::vertices_per_cell;

    /// With contact: one body's nodal fields, swapped into the vectors
    /// above while a pass works on that body's points (each_body()).
    struct BodyFields
    {
      Vector mass, momentum, force, velocity_old, velocity_new,
        velocity_stress, mass_gradient;
    };
    std::vector<BodyFields> body_fields;
    /// The body whose points the particle passes visit (each_body());
    /// all bodies' when invalid.
    unsigned int body_filter = numbers::invalid_unsigned_int;

    /// for_each_point() on all points, or with @p one_body on those of
    /// body_filter's body.
    template <unsigned int what, bool one_body, typename PointUpdate>
    void
    for_each_point_of(const Vector &velocity,
                      const Vector *previous_velocity,
                      PointUpdate  &update) const;

    /// particle_to_grid(), with @p with_contact also the mass gradient and,
    /// in a pass of each_body(), on body_filter's points only.
    template <bool with_contact>
    void
    particle_to_grid_of(const bool forces, const bool collect_time_step_sums);

    /// @p pass once, or with contact once per body on that body's points
    /// and nodal fields. Always inlined, so that the passes in step() keep
    /// their constant arguments (the compiler's clones of the transfers,
    /// explicit_mpm.cc).
    template <typename Pass>
    [[gnu::always_inline]] inline void
    each_body(Pass &&pass);

    /// With contact: the contact correction of each body's
    /// @p velocity, with the velocity conditions applied again after it.
    void
    correct_contact(Vector BodyFields::*velocity);

    /// With contact: the bodies' sums in the vectors above (mass, and the
    /// centre-of-mass velocities), what the output shows.
    void
    sum_body_fields();

    /// Strain, stress and volume of one point from the velocity gradient.
    void
    update_particle_stress(double                     *props,
                           const Tensor<2, dim>       &velocity_gradient,
                           const double                dt,
                           const types::particle_index id,
                           InvertedVolumes            &inverted) const;

    /// 1 / extent per direction of cell @p c (a Cartesian box).
    std::array<double, dim>
    inverse_extents(const unsigned int c) const
    {
      std::array<double, dim> inverse;
      for (unsigned int d = 0; d < dim; ++d)
        inverse[d] = 1. / cells.extents[c][d];
      return inverse;
    }

    /// A cell's nodal values of a ghosted nodal vector, values[a][v] for
    /// component a at vertex v.
    std::array<std::array<double, n_vertices>, dim>
    cell_values(const Vector                                     &field,
                const std::array<unsigned int, n_vertices * dim> &dofs) const
    {
      std::array<std::array<double, n_vertices>, dim> values;
      for (unsigned int v = 0; v < n_vertices; ++v)
        for (unsigned int a = 0; a < dim; ++a)
          values[a][v] = field.local_element(dofs[v * dim + a]);
      return values;
    }

    /// Per owned and ghost cell (CellTable index; invalid indices for the
    /// artificial ones): its nodal entries as indices into the vectors'
    /// local storage, vertex-major, and whether any of them is a hanging
    /// node.
    std::vector<std::array<unsigned int, n_vertices * dim>> cell_dofs;
    std::vector<unsigned char>                              cell_constrained;

    /// Adds the nodal entries of the owned cells among @p node_cells to
    /// the region.
    void
    add_active_dofs(const std::vector<unsigned int> &node_cells);

    /// The vectors (with the layout of mass) kept zero outside the region:
    /// the nodal vectors of this class, and those of add_nodal_field().
    std::vector<Vector *> nodal_fields;

    /// The active region (update_active_region()); dof_marks[i] ==
    /// mark_value marks entry i as in it.
    std::vector<unsigned int> occupied;
    std::vector<unsigned int> active;
    std::vector<unsigned int> dof_marks;
    unsigned int              mark_value = 0;
    /// c dt / (1 + c dt) of the last update_grid(): G2P's damping of the
    /// points' own velocity (mass_damping).
    double point_damping = 0;


    /// Whether the last P2G collected viscous_diagonal.
    bool                                             viscous_floor = false;
    mutable typename GIMPInterpolation<dim>::Weights gimp_weights;

    /// The moving-mesh step (seed 2 section 2.2): a Lagrangian FEM with the
    /// material points as quadrature points. The nodal velocity and
    /// displacement persist; the points' reference locations never change.
    void
    step_moving_mesh(const std::function<void()> &choose,
                     const double                &dt,
                     const double                &dt_velocity,
                     const double                 time);

    const BackgroundGrid<dim> &grid;
    CellTable<dim>            &cells;
    MaterialPoints<dim>       &points;
    const Bodies<dim>         &bodies;
    /// Per body, its material (doc/architecture.md, "Material models"):
    /// the stress pass calls the concrete model's update, picked here once:
    /// the elastic rate form (seed 2 eq. 27-28), the stress of F of a
    /// finite-strain solid, or, for a fluid, the equation of state of
    /// WCMPM (seed 1 eq. 19-20, 24). Exactly one pointer is set.
    struct BodyModel
    {
      const LinearElastic<dim>  *elastic;
      const Hyperelastic<dim>   *hyperelastic;
      const NewtonianFluid<dim> *fluid;
      double                     reference_density;
    };
    std::vector<BodyModel> body_models;
    /// The body force per unit mass (BodyForce::value(): gravity minus the
    /// frame's acceleration), which the Simulator updates before each step.
    const Tensor<1, dim>      &body_force;
  };
} // namespace impm
