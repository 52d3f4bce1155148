#pragma once

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/grid/background_grid.h>
#include <impm/critical_time_step/critical_time_step_formulas.h>
#include <impm/materials/bodies.h>
#include <impm/materials/hyperelastic.h>
#include <impm/particles/material_points.h>

#include <boost/signals2/connection.hpp>

#include <array>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// When the particle stress is updated within a step (seed 2 section 2, Fig.
  /// 2).
  enum class StressUpdateScheme
  {
    USF,  ///< update stress first: from the grid velocity of the P2G momentum
    USL,  ///< update stress last: from the updated grid velocity
    MUSL, ///< modified USL: from the grid velocity of the remapped updated
          ///< particle momentum (eq. 47-48)
    moving_mesh ///< fully Lagrangian (section 2.2): the grid moves with the
                ///< points, which keep their cells; USL stress update
  };

  /// The `Time stepping/Scheme` value of @p scheme: USF, USL, MUSL, moving
  /// mesh.
  std::string
  stress_update_scheme_name(const StressUpdateScheme scheme);

  /// Which critical time step estimate the explicit MPM uses (seed 2).
  enum class CriticalTimeStepFormula
  {
    original, ///< eq. 45, cell by cell
    one_cell, ///< eq. 75, cell by cell with the cell's own nodal masses
    two_cell  ///< eq. 46 (USL) or 60-61 (MUSL, USF), every two-cell pair
  };

  /**
   * The time step of the explicit MPM: `CFL number` times the critical time
   * step of the chosen formula, capped by `Maximum time step`, or a `Fixed
   * time step`. Owns subsection "Time stepping".
   *
   * With c_p^2 = M / rho_p (M the wave modulus, rho_p = m_p / V_p the
   * current density), or (M + sigma_p,dd) / rho_p with the sound speed
   * modification (eq. 72-73):
   * - original (eq. 45): min over cells with material of h / max_p c_p;
   * - one cell (eq. 75): alpha_1c h / max_p c_p per cell and direction,
   *   with the partly reconstructed (the cell's own) nodal masses;
   * - two cell (eq. 44, 59): alpha h / max_p c_p over every pair of
   *   neighbouring cells along each direction that holds material, with the
   *   decoupled directional masses of eq. 78; fully reconstructed nodal
   *   masses for USL, partly reconstructed ones for MUSL and USF, as seed 2
   *   section 5.1 finds best. A pair holding a single point, for which
   *   MUSL's coefficient is undefined (eq. 77), gets that point's exact
   *   ratio, alpha = 2. A pair across a refinement level
   * change is evaluated as the cell alone (a neighbour without mass), which
   *   underestimates.
   * As in seed 2, the nodal masses are those of the reconstruction whatever
   * the boundary conditions: a node on a wall that holds its velocity
   * counts with its mass, although it has no degree of freedom. This
   * underestimates next to walls (the exact ratio removes the node, see
   * benchmarks/stability); treating such nodes as infinitely heavy was
   * tried and made USL fail at impacts on walls at CFL 0.5-0.8.
   * The minimum over all directions, pairs and ranks is returned. Scheme
   * moving mesh uses USL's formulas in the moved cells (h = the shortest
   * moved edge along the direction).
   */
  template <int dim>
  class CriticalTimeStep
  {
  public:
    ~CriticalTimeStep()
    {
      table_connection.disconnect();
    }

    static void
    declare_parameters(ParameterHandler &prm);

    void
    parse_parameters(ParameterHandler &prm);

    /// The critical time step of the formula (before the CFL number); in
    /// a moving mesh, @p mesh_displacement moves the cells.
    double
    critical_time_step(const BackgroundGrid<dim> &grid,
                       const MaterialPoints<dim> &points,
                       const Bodies<dim>         &bodies,
                       const LinearAlgebra::distributed::Vector<double>
                                 *mesh_displacement  = nullptr,
                       const bool use_collected_sums = false) const;

    /// The critical time step of @p formula with the nodal masses chosen
    /// by @p fully_reconstructed (the stability analysis sweeps these).
    double
    critical_time_step(const BackgroundGrid<dim>    &grid,
                       const MaterialPoints<dim>    &points,
                       const Bodies<dim>            &bodies,
                       const CriticalTimeStepFormula formula,
                       const bool                    musl,
                       const bool                    fully_reconstructed,
                       const LinearAlgebra::distributed::Vector<double>
                                 *mesh_displacement  = nullptr,
                       const bool use_collected_sums = false) const;

    /// The step to take: fixed, or CFL x critical, capped by the maximum.
    double
    time_step(const BackgroundGrid<dim> &grid,
              const MaterialPoints<dim> &points,
              const Bodies<dim>         &bodies,
              const LinearAlgebra::distributed::Vector<double>
                        *mesh_displacement  = nullptr,
              const bool use_collected_sums = false) const;

    /**
     * The per-cell sums of the formulas can be collected by a pass over the
     * points that the step makes anyway (ExplicitMPM's first P2G), instead
     * of a pass of their own: begin_sums(), then add_point() for every
     * locally owned point, then the functions above with
     * @p use_collected_sums = true.
     */
    void
    begin_sums(const Triangulation<dim>     &tria,
               const Bodies<dim>            &bodies,
               const CriticalTimeStepFormula formula) const;

    /// One point of the cell with active index @p cell_index: its reference
    /// location and properties (ParticleProperties).
    void
    add_point(const unsigned int cell_index,
              const Point<dim>  &reference_location,
              const double      *properties) const
    {
      using Props = ParticleProperties<dim>;
      if (!is_touched[cell_index])
        {
          is_touched[cell_index] = 1;
          touched.push_back(cell_index);
        }
      auto        &m    = moments[cell_index];
      const double mass = properties[Props::mass];
      const double rho  = mass / properties[Props::volume];
      const auto  &body = sums_bodies[sums_bodies.size() == 1 ?
                                        0 :
                                        Bodies<dim>::body_of(properties)];
      Tensor<2, dim> F;
      if (body.hyperelastic != nullptr)
        F = read_deformation_gradient<dim>(properties +
                                           Props::deformation_gradient);
      for (unsigned int d = 0; d < dim; ++d)
        {
          // Eq. 73: M + sigma_dd (the diagonal comes first in the unrolled
          // symmetric tensor); a point compressed beyond its modulus sets
          // no limit. A finite-strain solid's M is the longitudinal
          // modulus of its present state.
          const double M =
            body.hyperelastic != nullptr ?
              body.hyperelastic->longitudinal_modulus(F, d) :
              body.wave_modulus;
          const double c2 =
            std::max(M + (sound_speed_modification ?
                            properties[Props::stress + d] :
                            0.),
                     0.) /
            rho;
          if (sums_full_moments)
            m[d].add(mass, reference_location[d], c2);
          else if (c2 > m[d].max_sound_speed_squared)
            m[d].max_sound_speed_squared = c2;
        }
    }

    StressUpdateScheme      scheme  = StressUpdateScheme::USL;
    CriticalTimeStepFormula formula = CriticalTimeStepFormula::original;
    bool                    sound_speed_modification = false;
    double                  cfl_number               = 0.5;
    /// `Time stepping/Mass damping`: c (1/s) of ExplicitMPM::mass_damping.
    double mass_damping = 0;
    double                  maximum_time_step        = 0;
    double                  fixed_time_step          = 0;

  private:
    using Moments = std::array<CriticalTimeStepFormulas::CellMoments, dim>;
    /// Per active cell index: the directional moments, and the fully
    /// reconstructed masses of the cell's lower and upper faces.
    mutable std::vector<Moments>                                moments;
    mutable std::vector<std::array<std::array<double, 2>, dim>> face_masses;
    /// Per active cell index: the active cell index of the pair neighbour
    /// across each face, -1 where there is none; rebuilt after any change
    /// of the triangulation (adaptive refinement, repartitioning).
    mutable std::vector<std::array<int, 2 * dim>> neighbors;
    /// Per active cell index, found once per grid: the iterator, its
    /// extents, ownership.
    mutable std::vector<typename Triangulation<dim>::active_cell_iterator>
                                                 cells;
    mutable std::vector<std::array<double, dim>> cell_extents;
    mutable std::vector<char>                    owned;
    /// The locally owned cells the present sums hold points of.
    mutable std::vector<unsigned int> touched;
    mutable std::vector<char>         is_touched;

    void
    update_cell_table(const Triangulation<dim> &tria) const;
    mutable const Triangulation<dim>  *table_triangulation = nullptr;
    mutable bool                       table_changed       = true;
    mutable boost::signals2::connection table_connection;
    /// Per body: the constant modulus, or the finite-strain model whose
    /// modulus follows the point's F.
    struct BodyModulus
    {
      double                   wave_modulus = 0;
      const Hyperelastic<dim> *hyperelastic = nullptr;
    };
    mutable std::vector<BodyModulus> sums_bodies;
    mutable bool   sums_full_moments = true;
  };
} // namespace impm
