#pragma once

#include <deal.II/base/timer.h>

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/free_surface/level_set.h>

#include <array>
#include <functional>
#include <memory>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The cell-centred pressure Poisson problem of iMPM (seed 1 eq. 28-32,
   * 40-41): one unknown per fluid cell,
   *
   *   sum_faces T_f (p_C - p_N) = -V_C laplacian_C,   T_f = A_f / d_f,
   *
   * the two-point flux form of the 2 dim + 1 point Laplacian (eq. 30-31) that
   * stays symmetric and conservative across hanging faces (one flux per
   * subface, d_f the centre-to-centre distance). At a hanging face with
   * fluid on both sides the flux is that of the whole face between the
   * coarse cell and the mean of the fine cells, T_C (p_C - mean p_f), which
   * is consistent (exact for linear p) and keeps the matrix symmetric
   * positive definite; next to air each subface has its own two-point
   * flux with the ghost pressure. At a face to an air cell the
   * ghost pressure p_G = (p_fs + (theta - 1) p_C) / theta (eq. 40) with
   * theta = phi_C / (phi_C - phi_N) from the level set puts T_f / theta on
   * the diagonal and T_f p_fs / theta on the right (eq. 41). Solid walls
   * (no slip, free slip, fixed) have no flux (grad p . n = 0, section 4.3);
   * behind free and open faces is air, with the surface on the face.
   *
   * The matrix is symmetric positive definite whenever every fluid region
   * touches air; it is solved by CG with Trilinos ML (AMG, symmetric
   * Gauss-Seidel smoothing) or Jacobi. The matrix has a row for every cell
   * of a superset of the fluid cells (the fluid cells and `superset_layers`
   * layers of face neighbours when it was built; the others have decoupled
   * rows with p = 0), so its sparsity pattern and the AMG aggregates last
   * while the fluid stays in the superset and the grid is the same; with
   * `Reuse preconditioner` the hierarchy is then recomputed on the kept
   * aggregates instead of built anew, within an iteration budget (solve()).
   */
  template <int dim>
  class PressurePoissonProblem
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm);

    /// theta of eq. 40: the fraction of the centre distance from the fluid
    /// centre to the surface, never below theta_min.
    static double
    theta(const double phi_fluid, const double phi_air)
    {
      const double t = phi_fluid / (phi_fluid - phi_air);
      return t > theta_min ? (t < 1 ? t : 1.) : theta_min;
    }
    static constexpr double theta_min = 0.01;

    /// True if cells behind box face @p boundary_id are air.
    bool
    air_behind(const unsigned int boundary_id) const
    {
      return boundary_types[boundary_id] == BoundaryType::free ||
             boundary_types[boundary_id] == BoundaryType::open;
    }

    /**
     * Assembles and solves with the right-hand side laplacian[C] (the
     * wanted Laplacian of p at each fluid cell centre, (rho/dt) div v* in
     * eq. 28) and the surface pressure of `surface_pressure`; fills
     * `pressure` (owned and ghost cells; air cells hold 0). Returns the CG
     * iterations. Throws RunFailure when CG does not converge.
     */
    unsigned int
    solve(const CellTable<dim>      &table,
          const LevelSet<dim>       &level_set,
          const std::vector<double> &laplacian);

    /**
     * The second solve of a step, with the matrix and preconditioner of the
     * last solve(): the right-hand side @p laplacian alone, zero at the
     * surface (p_fs = 0), into the fluid cells of @p result (owned ones,
     * then the ghosts from their owners; the others keep their values:
     * @p result is sized to the table and holds 0 there). iMPM takes from `pressure` the part of the
     * projection that removes the divergence v^n brought from the last step
     * and divides it by that step's dt instead (doc/incompressible_mpm.md,
     * "The pressure of the increment"). CG starts from zero. Returns the CG
     * iterations; throws
     * RunFailure when CG does not converge.
     */
    unsigned int
    solve_residual(const CellTable<dim>      &table,
                   const LevelSet<dim>       &level_set,
                   const std::vector<double> &laplacian,
                   std::vector<double>       &result);

    /// p_fs (eq. 41-43) at the crossing theta of the way from fluid cell
    /// `fluid` to air cell `air` (-1: air behind a box face, theta = 1/2);
    /// p_fs = p_air = 0 without surface tension.
    double
    surface_pressure_at(const unsigned int fluid,
                        const int          air,
                        const double       theta) const
    {
      return surface_pressure ? surface_pressure(fluid, air, theta) : 0.;
    }
    std::function<double(unsigned int, int, double)> surface_pressure;

    /**
     * The ghost pressure p_G = (p_fs + (theta - 1) p_F) / theta (eq. 40) in
     * air cell @p air next to fluid cell @p fluid (-1: the air behind a box
     * face, theta = 1/2), with theta from the level set @p phi: what the
     * nodal pressure gradient (eq. 44-51) reads across the free surface.
     * The matrix holds the same substitution as T / theta on the diagonal
     * and T p_fs / theta on the right (eq. 41); this is the one place eq. 40
     * is evaluated outside it.
     */
    double
    ghost_pressure(const unsigned int          fluid,
                   const int                   air,
                   const std::vector<double>  &phi) const
    {
      const double t = air < 0 ? 0.5 : theta(phi[fluid], phi[air]);
      return (surface_pressure_at(fluid, air, t) + (t - 1) * pressure[fluid]) /
             t;
    }

    /// True if @p face of @p cell is a hanging face with fluid on both
    /// sides (then the consistent flux of the whole face is used); valid
    /// after solve() numbered the cells.
    bool
    hanging_face_is_fluid(const CellTable<dim>                &table,
                          const typename CellTable<dim>::Face &face,
                          const unsigned int                   cell) const;

    std::array<BoundaryType, 2 * dim + 1> boundary_types;
    std::vector<double>               pressure;

    /**
     * Solids in the fluid (doc/solids_and_fsi.md): per cell of the table
     * (owned and ghost), k = rho_fluid / rho_cell, rho_cell the density of
     * the cell's points (sum m / sum V; 1 where it has none). The problem
     * is then the variable-density projection div (k grad p) = (rho_fluid /
     * dt) div v*: each face's T_f is multiplied by its k
     * (face_density_ratio()); iMPM's correction takes the nodal density
     * instead. Empty for a fluid alone (k = 1).
     */
    std::vector<double> density_ratio;

    /// k of @p face of fluid cell @p cell: the mean of the two cells' k
    /// (of the coarse cell and the mean of the fine ones at a hanging face
    /// with fluid on both sides); the fluid cell's own k where the other
    /// side is air (the ghost fluid's) or the boundary.
    double
    face_density_ratio(const CellTable<dim>                &table,
                       const typename CellTable<dim>::Face &face,
                       const unsigned int                   cell,
                       const bool neighbor_is_fluid) const
    {
      if (density_ratio.empty())
        return 1;
      const double k = density_ratio[cell];
      if (face.neighbor < 0 || !neighbor_is_fluid)
        return k;
      if (!hanging_face_is_fluid(table, face, cell))
        return 0.5 * (k + density_ratio[face.neighbor]);
      const double coarse =
        density_ratio[face.relation == 2 ? cell : face.neighbor];
      double       fine   = 0;
      for (unsigned int g = face.group_begin; g < face.group_end; ++g)
        fine += density_ratio[table.group_cells[g]];
      return 0.5 * (coarse + fine / (face.group_end - face.group_begin));
    }

    double       relative_tolerance    = 1e-8;
    unsigned int maximum_iterations    = 1000;
    bool         use_amg               = true;
    bool         reuse_preconditioner  = true;

    /// Totals over all solves (wall seconds on this rank, iterations,
    /// fluid cells).
    double             assembly_time     = 0;
    double             setup_time        = 0;
    double             cg_time           = 0;
    unsigned long long total_iterations  = 0;
    unsigned long long total_fluid_cells = 0;
    unsigned int       n_solves          = 0;
    /// The same for the solves of solve_residual().
    unsigned long long residual_iterations = 0;
    unsigned int       n_residual_solves   = 0;
    /// The run's per-phase timer (assembly, AMG set-up, CG); none when null.
    TimerOutput *timer_output = nullptr;
    unsigned int       n_setups          = 0;
    unsigned int       n_recomputes      = 0;
    /// How often the superset of the fluid cells (the matrix's rows and
    /// sparsity pattern) was built.
    unsigned int       n_supersets       = 0;
    /// Layers of face neighbours around the fluid cells in the superset.
    static constexpr unsigned int superset_layers = 3;
    unsigned int       last_iterations   = 0;

    /// The solve counters and timings, by name (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    /// Forgets the AMG hierarchy and the fluid numbering it was built for:
    /// the next solve sets it up anew, as a resumed run's first one does.
    void
    reset_preconditioner();

  private:
    // Drops the kept AMG hierarchy at a checkpoint, so that a resumed

    [[noreturn]] void
    throw_not_converged(const int          n_cells,
                        const unsigned int steps,
                        const double       residual,
                        const double       tolerance) const;

    /// CG iterations of the first solve with the present hierarchy, and
    /// whether the next solve must set it up again.
    unsigned int iterations_after_setup = 0;
    bool         rebuild_next           = false;

    /// 1 for the fluid cells of the present solve (owned and ghost), the
    /// list of those cells, and the grid generation both were filled for.
    std::vector<unsigned char>               fluid;
    std::vector<unsigned int>                fluid_cells;
    /// Fluid cells of the last solve(), all ranks.
    int                                      n_global_fluid_cells = 0;
    unsigned int                             fill_generation = ~0u;
    /// The matrix row of each cell of the superset, -1 elsewhere.
    std::vector<int>                         global_index;
    unsigned int                             previous_generation = 0;
    IndexSet                                 owned_rows;
    TrilinosWrappers::SparseMatrix           matrix;
    std::unique_ptr<TrilinosWrappers::PreconditionBase> preconditioner;
    TrilinosWrappers::MPI::Vector            solution, rhs;
  };
} // namespace impm
