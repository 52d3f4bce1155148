#pragma once

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/particles/material_points.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The viscous force of iMPM's step 2 taken backward in time
   * (`Incompressible/Viscous step = implicit`, doc/incompressible_mpm.md,
   * "The implicit viscous step"): instead of v* = v^n + dt / m (f_ext -
   * K v^n_lagged) (eq. 26-27 with the last step's deviatoric stress, stable
   * for dt <= rho h^2 / (2 dim mu) only), the nodes solve
   *
   *   (M / dt + K) v* = M / dt v^n + f_ext,
   *
   * M the lumped nodal mass, K the viscous operator of the deviatoric stress
   * s = 2 mu dev(D) (eq. 24) with the fluid points as quadrature points:
   *
   *   K_(Ia)(Jc) = sum_p V_p mu (delta_ac grad N_I . grad N_J
   *                + d_c N_I d_a N_J - 2 / dim d_a N_I d_c N_J).
   *
   * K is symmetric positive semi-definite and M / dt positive at every node
   * with mass, so the system is SPD for any dt: the step's limit is then the
   * advective one alone, and no node needs the explicit step's mass floor.
   * It is solved for the increment over the explicit prediction without the
   * viscous force, delta = v* - v_e, on which the velocity conditions
   * (walls, hanging nodes, inflow faces) are homogeneous, by CG with the
   * diagonal as preconditioner (the system is a mass matrix plus dt times a
   * Laplacian-like operator: at the advective step of a viscous scene,
   * dt mu / (rho h^2) is O(1) and the condition number small), from the
   * last step's delta.
   */
  template <int dim>
  class ImplicitViscosity
  {
  public:
    using Vector = LinearAlgebra::distributed::Vector<double>;
    /// Per cell of the table, its velocity dofs as indices into the nodal
    /// vectors' local storage, [vertex * dim + component]
    /// (ExplicitMPM::local_cell_dofs(); the partitioner of @p mass in
    /// solve() gives the global ones).
    using CellDofs =
      std::vector<std::array<unsigned int, (1u << dim) * dim>>;

    /// `Viscous step` in the subsection the caller has entered
    /// (Incompressible).
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm);

    /// Whether the viscous force is implicit.
    bool enabled = false;
    /// `Viscous step = automatic`: choose() decides at t = 0.
    bool automatic = false;

    /**
     * With `automatic`, the implicit step if @p first_step, the run's first
     * step without the viscous limit (the fixed one, or the CFL limits at
     * t = 0), exceeds a quarter of @p explicit_limit = rho h^2 / (2 dim mu)
     * at the finest occupied cell: from about there on the explicit step's
     * viscous mass floor binds at full nodes and lowers the viscosity
     * (doc/incompressible_mpm.md, "Choosing the viscous step").
     */
    void
    choose(const double first_step, const double explicit_limit);

    /**
     * v* from the prediction @p velocity (v_e = v^n + dt f_ext / m with the
     * velocity conditions applied, ghosted) over @p cells (owned cells of
     * @p table with points); the points of body 0 are the quadrature
     * points; @p cell_dofs are the cells' dofs. The matrix's sparsity
     * covers @p pattern_cells (owned cells, a
     * superset of @p cells) and is rebuilt when @p cells leave it. Adds
     * delta to the owned entries of @p velocity and, if not null, of
     * @p velocity_star (v_e with the hanging nodes only), applies their
     * conditions and updates their ghosts. With @p pressure_velocity
     * (-grad p^n / rho of the last step, ghosted) the viscous operator acts
     * on v_e + dt pressure_velocity, the prediction with the last
     * pressure's gradient, instead of v_e (incremental pressure correction:
     * a flow in balance is not changed by the split into this step and the
     * projection); delta is still added to v_e. Returns the CG iterations;
     * a solve that does not converge is a RunFailure.
     */
    unsigned int
    solve(const BackgroundGrid<dim>       &grid,
          const CellTable<dim>            &table,
          const MaterialPoints<dim>       &points,
          const std::vector<unsigned int> &cells,
          const std::vector<unsigned int> &pattern_cells,
          const CellDofs                  &cell_dofs,
          const std::vector<unsigned int> &active_dofs,
          const unsigned int               n_active_owned,
          const Vector                    &mass,
          const double                     viscosity,
          const double                     dt,
          Vector                          &velocity,
          Vector                          *velocity_star,
          const Vector                    *pressure_velocity = nullptr);

    /// CG stops at this fraction of the right-hand side's norm (the
    /// pressure solve's default).
    static constexpr double relative_tolerance = 1e-8;

    /// Solves, CG iterations in all, sparsity patterns built, wall seconds
    /// in all and of them in the assembly (the sparsity included; this
    /// rank).
    unsigned int n_solves = 0, total_iterations = 0, n_patterns = 0;
    double       solve_time = 0, assembly_time = 0;

    void
    save(SavedState &state) const;
    void
    load(const SavedState &state);

    /// The next solve starts from delta = 0 rather than the last one's: a
    /// run that writes a checkpoint does so, as the resumed run (which does
    /// not have it) must, so that both continue alike (doc/checkpoint.md).
    void
    reset_start()
    {
      if (increment.size() > 0)
        increment = 0;
    }

  private:
    /// The constraints of delta for the grid of `generation` (if it
    /// changed), the sparsity and the matrix on @p pattern_cells.
    void
    reinit(const BackgroundGrid<dim>         &grid,
           const CellTable<dim>              &table,
           const std::vector<unsigned int>   &pattern_cells,
           const CellDofs                    &cell_dofs,
           const Utilities::MPI::Partitioner &partitioner);

    unsigned int generation = ~0u;
    /// Per cell of the table: whether the sparsity covers it.
    std::vector<char> in_pattern;
    /// Per cell of the table: its block of fast_entries, or -1 (a cell
    /// with a constrained or a ghost dof: AffineConstraints assembles it).
    std::vector<int> fast_block;
    /// Per block, n_dofs^2 offsets of the cell matrix's entries (row-major)
    /// in the matrix's value storage.
    std::vector<std::size_t> fast_entries;
    /// Per owned row, the offset of its diagonal in the value storage.
    std::vector<std::size_t>       diagonal_place;
    static constexpr std::size_t   no_place = ~std::size_t(0);
    AffineConstraints<double>      increment_constraints;
    TrilinosWrappers::SparseMatrix matrix;
    TrilinosWrappers::MPI::Vector  increment, rhs;
    /// dt pressure_velocity with the conditions of delta (scratch).
    Vector predictor;
    /// 1 / diagonal, 0 in the rows that are zero.
    TrilinosWrappers::MPI::Vector inverse_diagonal;
  };
} // namespace impm
