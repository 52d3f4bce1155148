#include <deal.II/base/mpi.h>
#include <deal.II/base/timer.h>

#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/lac/vector.h>

#include <deal.II/dofs/dof_tools.h>

#include <impm/core/exceptions.h>
#include <impm/materials/bodies.h>
#include <impm/methods/impm/implicit_viscosity.h>
#include <impm/particles/particle_properties.h>
#include <impm/particles/shape_functions.h>

#include <Epetra_CrsMatrix.h>
#include <algorithm>
#include <limits>
#include <sstream>

namespace impm
{
  namespace
  {
    /// The preconditioner dst = D^-1 src with the inverse diagonal given.
    struct InverseDiagonal
    {
      const TrilinosWrappers::MPI::Vector &inverse;

      void
      vmult(TrilinosWrappers::MPI::Vector       &dst,
            const TrilinosWrappers::MPI::Vector &src) const
      {
        dst = src;
        dst.scale(inverse);
      }
    };

    /// The start of @p A's value storage (row 0's view), which holds every
    /// row's values in one array once the storage is optimized; nullptr
    /// otherwise.
    double *
    value_storage(Epetra_CrsMatrix &A)
    {
      double *values    = nullptr;
      int    *columns   = nullptr;
      int     n_entries = 0;
      if (!A.StorageOptimized() || A.NumMyRows() == 0 ||
          A.ExtractMyRowView(0, n_entries, values, columns) != 0)
        return nullptr;
      return values;
    }

    /// A cell's global dofs from its local indices (vertex-major), in the
    /// finite element's order (that of get_dof_indices()).
    template <int dim, typename Array>
    void
    cell_dofs_in_fe_order(const BackgroundGrid<dim>            &grid,
                          const Array                          &cached,
                          const Utilities::MPI::Partitioner    &partitioner,
                          std::vector<types::global_dof_index> &dofs)
    {
      for (unsigned int v = 0; v < (1u << dim); ++v)
        for (unsigned int a = 0; a < dim; ++a)
          dofs[grid.local_dof[v][a]] =
            partitioner.local_to_global(cached[v * dim + a]);
    }
  } // namespace

  template <int dim>
  void
  ImplicitViscosity<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.declare_entry(
      "Viscous step",
      "automatic",
      Patterns::Selection("automatic|explicit|implicit"),
      "explicit: the deviatoric stress of the last step's velocity enters "
      "v* as a force (seed 1 eq. 26-27); the time step then also obeys the "
      "viscous limit rho h^2 / (2 dim mu). implicit: the viscous force of "
      "v* itself, a nodal SPD system solved by CG at every step; the step "
      "is limited by advection (and surface tension) only. automatic: "
      "implicit if the run's first step without the viscous limit is "
      "longer than a quarter of that limit at the finest occupied cell "
      "(where the explicit step's viscous mass floor starts to bind: a "
      "viscous scene), explicit otherwise (water at any practical cell "
      "size) and with Interpolation = GIMP; chosen once at t = 0 and "
      "printed in the run's first line (doc/incompressible_mpm.md).");
  }

  template <int dim>
  void
  ImplicitViscosity<dim>::parse_parameters(ParameterHandler &prm)
  {
    const std::string choice = prm.get("Viscous step");
    automatic                = choice == "automatic";
    enabled                  = choice == "implicit";
  }

  template <int dim>
  void
  ImplicitViscosity<dim>::choose(const double first_step,
                                 const double explicit_limit)
  {
    if (automatic)
      enabled = first_step > explicit_limit / 4;
  }

  template <int dim>
  void
  ImplicitViscosity<dim>::reinit(const BackgroundGrid<dim>       &grid,
                                 const CellTable<dim>            &table,
                                 const std::vector<unsigned int> &pattern_cells,
                                 const CellDofs                  &cell_dofs,
                                 const Utilities::MPI::Partitioner &partitioner)
  {
    if (generation != table.generation)
      {
        // delta is zero where the velocity is prescribed: the walls' lines
        // (homogeneous) and the inflow faces' nodes (not lines of the
        // grid's constraints, their values change with time); the hanging
        // nodes' lines as they are.
        increment_constraints.clear();
        increment_constraints.reinit(grid.locally_relevant_dofs);
        for (const auto &node : grid.inflow_dofs)
          if (increment_constraints.can_store_line(node.dof))
            increment_constraints.add_line(node.dof);
        increment_constraints.close();
        increment_constraints.merge(
          grid.velocity_constraints,
          AffineConstraints<double>::MergeConflictBehavior::right_object_wins,
          true);
        increment_constraints.close();
        increment.reinit(grid.locally_owned_dofs, grid.communicator);
        rhs.reinit(grid.locally_owned_dofs, grid.communicator);
        inverse_diagonal.reinit(grid.locally_owned_dofs, grid.communicator);
        generation = table.generation;
      }

    // The couplings of the cells of @p pattern_cells only: the matrix's
    // cost (its zeroing, CG's products) follows the region, not the box.
    in_pattern.assign(table.n_cells(), 0);
    TrilinosWrappers::SparsityPattern    sparsity(grid.locally_owned_dofs,
                                               grid.locally_owned_dofs,
                                               grid.locally_relevant_dofs,
                                               grid.communicator);
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (const unsigned int c : pattern_cells)
      {
        in_pattern[c] = 1;
        cell_dofs_in_fe_order(grid, cell_dofs[c], partitioner, dofs);
        increment_constraints.add_entries_local_to_global(dofs,
                                                          sparsity,
                                                          false);
      }
    sparsity.compress();
    matrix.reinit(sparsity);
    ++n_patterns;

    // The cells whose dofs are all owned and free (most of them): the
    // places of their cell matrix's entries in the matrix's storage, so that
    // the assembly adds to them directly. Trilinos' insertion searches every
    // entry's column and cost more than the rest of the assembly
    // (doc/incompressible_mpm.md).
    fast_block.assign(table.n_cells(), -1);
    fast_entries.clear();
    diagonal_place.clear();
    auto &A = const_cast<Epetra_CrsMatrix &>(matrix.trilinos_matrix());
    const double *const base = value_storage(A);
    if (base == nullptr)
      return;
    int *columns   = nullptr;
    int  n_entries = 0;
    // The diagonal's place in every owned row (none: a row without entries).
    diagonal_place.assign(A.NumMyRows(), no_place);
    for (int row = 0; row < A.NumMyRows(); ++row)
      {
        double *row_values = nullptr;
        A.ExtractMyRowView(row, n_entries, row_values, columns);
        const int diagonal = A.LCID(A.GRID(row));
        for (int k = 0; k < n_entries; ++k)
          if (columns[k] == diagonal)
            diagonal_place[row] = row_values + k - base;
      }
    const unsigned int n_dofs = dofs.size();
    for (const unsigned int c : pattern_cells)
      {
        cell_dofs_in_fe_order(grid, cell_dofs[c], partitioner, dofs);
        bool fast = true;
        for (const auto i : dofs)
          if (!grid.locally_owned_dofs.is_element(i) ||
              increment_constraints.is_constrained(i))
            fast = false;
        if (!fast)
          continue;
        fast_block[c] = fast_entries.size() / (n_dofs * n_dofs);
        for (unsigned int i = 0; i < n_dofs; ++i)
          {
            double *row_values = nullptr;
            A.ExtractMyRowView(A.LRID(static_cast<int>(dofs[i])),
                               n_entries,
                               row_values,
                               columns);
            for (unsigned int j = 0; j < n_dofs; ++j)
              {
                const int column = A.LCID(static_cast<int>(dofs[j]));
                const int k =
                  std::find(columns, columns + n_entries, column) - columns;
                AssertIndexRange(k, n_entries);
                fast_entries.push_back(row_values + k - base);
              }
          }
      }
  }

  template <int dim>
  unsigned int
  ImplicitViscosity<dim>::solve(const BackgroundGrid<dim>       &grid,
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
                                const Vector *pressure_velocity)
  {
    Timer       timer;
    const auto &partitioner = *mass.get_partitioner();
    // The sparsity lasts while the cells with points stay in the region it
    // was built on (three layers around them then): several steps.
    bool covered = generation == table.generation && matrix.m() > 0;
    for (const unsigned int c : cells)
      if (covered && !in_pattern[c])
        covered = false;
    if (Utilities::MPI::logical_or(!covered, grid.communicator))
      reinit(grid, table, pattern_cells, cell_dofs, partitioner);

    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = 1u << dim;
    const unsigned int     n_dofs     = grid.fe.n_dofs_per_cell();
    FullMatrix<double>     cell_matrix(n_dofs, n_dofs);
    dealii::Vector<double> cell_rhs(n_dofs), cell_velocity(n_dofs);
    std::vector<types::global_dof_index> dofs(n_dofs);
    Q1Shape<dim>                         shape;
    // G[v][w][a][b] = sum_p V_p d_a N_v d_b N_w over the cell's fluid
    // points: K of the class comment from it.
    std::vector<double> G(n_vertices * n_vertices * dim * dim);
    const auto          g = [&](unsigned int v,
                       unsigned int w,
                       unsigned int a,
                       unsigned int b) -> double          &{
      return G[((v * n_vertices + w) * dim + a) * dim + b];
    };

    // Incremental pressure correction: the viscous operator acts on the
    // velocity with the last step's pressure gradient applied.
    if (pressure_velocity != nullptr)
      {
        if (predictor.size() == 0 ||
            predictor.get_partitioner().get() != &partitioner)
          predictor.reinit(mass.get_partitioner());
        predictor.zero_out_ghost_values();
        for (unsigned int a = 0; a < n_active_owned; ++a)
          {
            const unsigned int k = active_dofs[a];
            predictor.local_element(k) =
              mass.local_element(k) > 0
                ? dt * pressure_velocity->local_element(k)
                : 0.;
          }
        increment_constraints.distribute(predictor);
        predictor.update_ghost_values();
      }
    matrix = 0;
    rhs    = 0;
    // The matrix's storage, for fast_entries and diagonal_place.
    auto   &A      = const_cast<Epetra_CrsMatrix &>(matrix.trilinos_matrix());
    double *values = diagonal_place.empty() ? nullptr : value_storage(A);
    for (const unsigned int c : cells)
      {
        std::array<double, dim> inverse_h;
        for (unsigned int d = 0; d < dim; ++d)
          inverse_h[d] = 1. / table.extents[c][d];
        std::fill(G.begin(), G.end(), 0.);
        bool any = false;
        for (const auto &point :
             points.handler.particles_in_cell(table.cells[c]))
          {
            const double *props = point.get_properties().data();
            if (Bodies<dim>::body_of(props) != 0)
              continue; // a solid's stress stays explicit
            any = true;
            shape.evaluate(point.get_reference_location(), inverse_h);
            const double V = props[Props::volume];
            for (unsigned int v = 0; v < n_vertices; ++v)
              for (unsigned int w = 0; w < n_vertices; ++w)
                for (unsigned int a = 0; a < dim; ++a)
                  for (unsigned int b = 0; b < dim; ++b)
                    g(v, w, a, b) +=
                      V * shape.gradient[a][v] * shape.gradient[b][w];
          }
        if (!any)
          continue;
        cell_matrix = 0;
        for (unsigned int v = 0; v < n_vertices; ++v)
          for (unsigned int w = 0; w < n_vertices; ++w)
            {
              double laplace = 0;
              for (unsigned int b = 0; b < dim; ++b)
                laplace += g(v, w, b, b);
              for (unsigned int a = 0; a < dim; ++a)
                for (unsigned int e = 0; e < dim; ++e)
                  cell_matrix(grid.local_dof[v][a], grid.local_dof[w][e]) =
                    viscosity * ((a == e ? laplace : 0.) + g(v, w, e, a) -
                                 2. / dim * g(v, w, a, e));
            }
        cell_dofs_in_fe_order(grid, cell_dofs[c], partitioner, dofs);
        for (unsigned int i = 0; i < n_dofs; ++i)
          cell_velocity[i] =
            velocity(dofs[i]) +
            (pressure_velocity != nullptr ? predictor(dofs[i]) : 0.);
        cell_matrix.vmult(cell_rhs, cell_velocity);
        cell_rhs *= -1.;
        if (fast_block[c] < 0)
          increment_constraints.distribute_local_to_global(cell_matrix,
                                                           cell_rhs,
                                                           dofs,
                                                           matrix,
                                                           rhs);
        else
          {
            const std::size_t *place =
              fast_entries.data() + fast_block[c] * n_dofs * n_dofs;
            for (unsigned int i = 0; i < n_dofs; ++i)
              {
                for (unsigned int j = 0; j < n_dofs; ++j)
                  values[place[i * n_dofs + j]] += cell_matrix(i, j);
                rhs(dofs[i]) += cell_rhs[i];
              }
          }
      }
    // M / dt at the owned nodes with mass that delta is free at.
    for (unsigned int a = 0; a < n_active_owned; ++a)
      {
        const unsigned int            k = active_dofs[a];
        const types::global_dof_index i = partitioner.local_to_global(k);
        if (mass.local_element(k) > 0 &&
            !increment_constraints.is_constrained(i))
          {
            const int row =
              values == nullptr ? -1 : A.LRID(static_cast<int>(i));
            if (row >= 0 && diagonal_place[row] != no_place)
              values[diagonal_place[row]] += mass.local_element(k) / dt;
            else
              matrix.add(i, i, mass.local_element(k) / dt);
          }
      }
    matrix.compress(VectorOperation::add);
    rhs.compress(VectorOperation::add);

    // Rows that no cell with fluid reached (nodes away from the fluid, on
    // any rank) are zero, with a zero right-hand side: the preconditioner
    // is 0 there, so that delta stays what it was in them, and the matrix
    // needs no identity rows. (Trilinos' Jacobi, with a small `min diagonal
    // value` for them, stalled CG on 2 ranks.)
    unsigned int iterations = 0;
    const double rhs_norm   = rhs.l2_norm();
    assembly_time += timer.wall_time();
    if (rhs_norm > 0)
      {
        matrix.trilinos_matrix().ExtractDiagonalCopy(
          *inverse_diagonal.trilinos_vector()(0));
        for (auto &d : inverse_diagonal)
          d = d > 0 ? 1. / d : 0.;
        // The last step's delta is the start (on the same grid): the
        // viscous force changes little from one step to the next.
        SolverControl                           control(1000,
                              relative_tolerance * rhs_norm,
                              /*log_history=*/false,
                              /*log_result=*/false);
        SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
        try
          {
            cg.solve(matrix, increment, rhs, InverseDiagonal{inverse_diagonal});
          }
        catch (const SolverControl::NoConvergence &e)
          {
            std::ostringstream message;
            message << "the implicit viscous step did not converge: CG "
                       "reached "
                    << e.last_step << " iterations with the residual "
                    << e.last_residual << " above "
                    << relative_tolerance * rhs_norm
                    << " (Incompressible/Viscous step = implicit); lower the "
                       "time step.";
            throw RunFailure(message.str());
          }
        iterations = control.last_step();
      }
    else
      increment = 0;

    // delta at the free owned nodes with mass (a zero row keeps whatever
    // the start had); the constrained ones follow from the conditions as
    // after the explicit update.
    for (Vector *v : {&velocity, velocity_star})
      {
        if (v == nullptr)
          continue;
        v->zero_out_ghost_values();
        for (unsigned int a = 0; a < n_active_owned; ++a)
          {
            const unsigned int            k = active_dofs[a];
            const types::global_dof_index i = partitioner.local_to_global(k);
            if (mass.local_element(k) > 0 &&
                !increment_constraints.is_constrained(i))
              v->local_element(k) += increment(i);
          }
      }
    grid.local_velocity_constraints.distribute(velocity);
    velocity.update_ghost_values();
    if (velocity_star != nullptr)
      {
        grid.local_hanging_node_constraints.distribute(*velocity_star);
        velocity_star->update_ghost_values();
      }

    ++n_solves;
    total_iterations += iterations;
    solve_time += timer.wall_time();
    return iterations;
  }

  template <int dim>
  void
  ImplicitViscosity<dim>::save(SavedState &state) const
  {
    state.set("viscous_implicit", enabled);
    state.set("viscous_n_solves", n_solves);
    state.set("viscous_total_iterations", total_iterations);
    state.set("viscous_n_patterns", n_patterns);
    state.set("viscous_solve_time", solve_time);
    state.set("viscous_assembly_time", assembly_time);
  }

  template <int dim>
  void
  ImplicitViscosity<dim>::load(const SavedState &state)
  {
    // Checkpoints from before the implicit step have none.
    if (!state.has("viscous_n_solves"))
      return;
    // What `automatic` chose at t = 0; a checkpoint from before the choice
    // was written with the explicit step.
    if (automatic)
      enabled = state.has("viscous_implicit") &&
                state.get_count("viscous_implicit", 1) != 0;
    const unsigned int most = std::numeric_limits<unsigned int>::max();
    n_solves                = state.get_count("viscous_n_solves", most);
    total_iterations        = state.get_count("viscous_total_iterations", most);
    n_patterns              = state.get_count("viscous_n_patterns", most);
    solve_time              = state.get("viscous_solve_time");
    assembly_time           = state.get("viscous_assembly_time");
  }

  template class ImplicitViscosity<1>;
  template class ImplicitViscosity<2>;
  template class ImplicitViscosity<3>;
} // namespace impm
