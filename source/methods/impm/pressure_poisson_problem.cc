#include <deal.II/base/mpi.h>
#include <deal.II/base/timer.h>

#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>

#include <impm/core/exceptions.h>
#include <impm/core/phase_timer.h>
#include <impm/methods/impm/pressure_poisson_problem.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <sstream>

namespace impm
{
  namespace
  {
    // Sums the values of repeated columns (the diagonal and the siblings
    // of hanging faces appear more than once).
    void
    merge_duplicates(std::vector<types::global_dof_index> &columns,
                     std::vector<double>                  &values)
    {
      std::vector<std::pair<types::global_dof_index, double>> entries;
      for (unsigned int i = 0; i < columns.size(); ++i)
        entries.emplace_back(columns[i], values[i]);
      std::sort(entries.begin(),
                entries.end(),
                [](const auto &a, const auto &b) {
                  return a.first < b.first;
                });
      columns.clear();
      values.clear();
      for (const auto &[column, value] : entries)
        if (!columns.empty() && columns.back() == column)
          values.back() += value;
        else
          {
            columns.push_back(column);
            values.push_back(value);
          }
    }
  } // namespace

  template <int dim>
  bool
  PressurePoissonProblem<dim>::hanging_face_is_fluid(
    const CellTable<dim>                &table,
    const typename CellTable<dim>::Face &face,
    const unsigned int                   cell) const
  {
    if (face.group_end == face.group_begin || face.neighbor < 0)
      return false;
    const unsigned int coarse = face.relation == 2 ? cell : face.neighbor;
    if (!fluid[coarse])
      return false;
    for (unsigned int g = face.group_begin; g < face.group_end; ++g)
      if (!fluid[table.group_cells[g]])
        return false;
    return true;
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure solver");
    prm.declare_entry("Relative tolerance",
                      "1e-8",
                      Patterns::Double(0, 1),
                      "CG stops when the residual of the pressure Poisson "
                      "problem falls below this fraction of the norm of its "
                      "right-hand side; in (0, 1).");
    prm.declare_entry("Maximum iterations",
                      "1000",
                      Patterns::Integer(1),
                      "CG iterations allowed per solve; a solve that does "
                      "not converge within them fails the run (exit 2).");
    prm.declare_entry("Preconditioner",
                      "AMG",
                      Patterns::Selection("AMG|Jacobi"),
                      "AMG: Trilinos ML algebraic multigrid; Jacobi: the "
                      "diagonal (for comparison).");
    prm.declare_entry("Reuse preconditioner",
                      "true",
                      Patterns::Bool(),
                      "Keep the AMG aggregates from one step to the next "
                      "while the fluid stays in the matrix's superset of "
                      "cells, and recompute the rest of the hierarchy on "
                      "them (false: a new hierarchy every step).");
    prm.leave_subsection();
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Pressure solver");
    relative_tolerance   = prm.get_double("Relative tolerance");
    maximum_iterations   = prm.get_integer("Maximum iterations");
    use_amg              = prm.get("Preconditioner") == "AMG";
    reuse_preconditioner = prm.get_bool("Reuse preconditioner");
    prm.leave_subsection();
    if (!(relative_tolerance > 0 && relative_tolerance < 1))
      throw InputError("Pressure solver/Relative tolerance = " +
                       Utilities::to_string(relative_tolerance) +
                       " is not allowed: it must lie in (0, 1).");
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::throw_not_converged(const int          n_cells,
                                                   const unsigned int steps,
                                                   const double       residual,
                                                   const double tolerance) const
  {
    std::ostringstream message;
    message << "the pressure Poisson problem (" << n_cells
            << " fluid cells) did not converge: CG reached " << steps
            << " iterations (Pressure solver/Maximum iterations = "
            << maximum_iterations << ") with the residual " << residual
            << " above the tolerance " << tolerance
            << "; raise the iterations or lower the time step.";
    throw RunFailure(message.str());
  }

  template <int dim>
  unsigned int
  PressurePoissonProblem<dim>::solve(const CellTable<dim>      &table,
                                     const LevelSet<dim>       &level_set,
                                     const std::vector<double> &laplacian)
  {
    const MPI_Comm            comm = table.communicator;
    const unsigned int        n    = table.n_cells();
    Timer                     timer;
    std::optional<PhaseTimer> phase;
    phase.emplace(timer_output, "assembly");

    // The fluid cells, owned and ghost ones (all in the level set's
    // region). The flags and the pressure are non-zero at the last solve's
    // fluid cells only, and only those are reset (doc/performance.md, cost
    // follows the fluid); a changed grid, or a pressure set from outside
    // (a refinement's transfer), fills them anew.
    const bool fresh = fluid.size() != n || pressure.size() != n ||
                       fill_generation != table.generation;
    if (fresh)
      {
        fluid.assign(n, 0);
        fluid_cells.clear();
        pressure.resize(n);
        fill_generation = table.generation;
      }
    std::vector<unsigned int> previous_fluid_cells;
    previous_fluid_cells.swap(fluid_cells);
    for (const unsigned int c : previous_fluid_cells)
      fluid[c] = 0;
    int n_fluid = 0;
    for (const unsigned int c : level_set.region)
      if (level_set.type[c] == CellType::fluid)
        {
          fluid[c] = 1;
          fluid_cells.push_back(c);
          n_fluid += table.owned[c];
        }
    const int n_global_fluid = Utilities::MPI::sum(n_fluid, comm);
    n_global_fluid_cells     = n_global_fluid;
    // After the warm start has read it: air holds p = 0.
    const auto clear_pressure = [&]() {
      if (fresh)
        std::fill(pressure.begin(), pressure.end(), 0.);
      else
        for (const unsigned int c : previous_fluid_cells)
          pressure[c] = 0;
    };
    if (n_global_fluid == 0)
      {
        clear_pressure();
        last_iterations = 0;
        return 0;
      }

    // The matrix has one row per cell of a superset of the fluid cells:
    // the fluid cells when it was built and `superset_layers` layers of
    // face neighbours around them. A cell of the superset that is not fluid
    // has the decoupled row diag = sum T_f, p = 0. The sparsity pattern,
    // and with `Reuse preconditioner` the AMG hierarchy, are kept while
    // every fluid cell is in the superset and the grid stays the same: the
    // surface moves by less than a cell per step, so the superset lasts
    // several steps where the set of fluid cells changes at every one
    // (doc/incompressible_mpm.md, the pressure solve).
    bool in_superset = global_index.size() == n;
    for (const unsigned int c : level_set.owned_region)
      if (fluid[c] && in_superset && global_index[c] < 0)
        in_superset = false;
    const bool same_superset =
      !Utilities::MPI::logical_or(!in_superset ||
                                    table.generation != previous_generation ||
                                    matrix.m() == 0,
                                  comm);
    previous_generation = table.generation;
    if (!same_superset)
      {
        // The superset: the fluid cells and their face neighbours, layer
        // by layer, the owners' marks going to the ghosts before the next
        // layer so that the set is the same on any number of ranks.
        std::vector<int> member(fluid.begin(), fluid.end());
        for (unsigned int layer = 0; layer < superset_layers; ++layer)
          {
            std::vector<int> next = member;
            for (const unsigned int c : level_set.owned_region)
              if (!member[c])
                for (auto f = table.faces_begin(c); f != table.faces_end(c);
                     ++f)
                  {
                    if (f->neighbor >= 0 && member[f->neighbor])
                      next[c] = 1;
                    for (unsigned int g = f->group_begin; g < f->group_end;
                         ++g)
                      if (member[table.group_cells[g]])
                        next[c] = 1;
                  }
            member.swap(next);
            table.exchange_to_ghosts(member);
          }
        // Number the owned cells of the superset contiguously per rank.
        global_index.assign(n, -1);
        int n_local = 0;
        for (const unsigned int c : level_set.owned_region)
          if (member[c])
            global_index[c] = n_local++;
        int offset = 0;
        MPI_Exscan(&n_local, &offset, 1, MPI_INT, MPI_SUM, comm);
        if (Utilities::MPI::this_mpi_process(comm) == 0)
          offset = 0;
        for (const unsigned int c : level_set.owned_region)
          if (global_index[c] >= 0)
            global_index[c] += offset;
        table.exchange_to_ghosts(global_index);
        const int n_rows = Utilities::MPI::sum(n_local, comm);

        owned_rows = IndexSet(n_rows);
        owned_rows.add_range(offset, offset + n_local);
        owned_rows.compress();
        TrilinosWrappers::SparsityPattern sparsity(owned_rows,
                                                   owned_rows,
                                                   comm);
        for (const unsigned int c : level_set.owned_region)
          if (global_index[c] >= 0)
            {
              sparsity.add(global_index[c], global_index[c]);
              for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
                {
                  if (f->neighbor >= 0 && global_index[f->neighbor] >= 0)
                    sparsity.add(global_index[c], global_index[f->neighbor]);
                  for (unsigned int g = f->group_begin; g < f->group_end; ++g)
                    if (global_index[table.group_cells[g]] >= 0)
                      sparsity.add(global_index[c],
                                   global_index[table.group_cells[g]]);
                }
            }
        sparsity.compress();
        // The hierarchy's smoothers refer to the matrix: it goes first.
        preconditioner.reset();
        matrix.reinit(sparsity);
        solution.reinit(owned_rows, comm);
        rhs.reinit(owned_rows, comm);
        ++n_supersets;
      }

    // Rows: two-point fluxes, ghost-fluid Dirichlet terms (eq. 40-41).
    matrix = 0;
    std::vector<types::global_dof_index> columns;
    std::vector<double>                  values;
    for (const unsigned int c : level_set.owned_region)
      {
        const int row = global_index[c];
        if (row < 0)
          continue;
        if (!fluid[c])
          {
            // A cell of the superset outside the fluid: p = 0, decoupled,
            // with the diagonal of a fluid cell of its size.
            double diagonal = 0;
            for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
              diagonal += f->area / f->distance;
            matrix.set(row, row, diagonal);
            rhs(row)      = 0;
            solution(row) = 0;
            continue;
          }
        columns.assign(1, row);
        values.assign(1, 0.);
        double volume = 1;
        for (unsigned int d = 0; d < dim; ++d)
          volume *= table.extents[c][d];
        double b = -volume * laplacian[c];
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          {
            // T_f = k A_f / d_f, k = rho_fluid / rho at the face (1 without
            // solids).
            const double k = face_density_ratio(
              table, *f, c, f->neighbor >= 0 && fluid[f->neighbor]);
            const double T = k * (f->area / f->distance);
            if (f->neighbor < 0)
              {
                if (air_behind(f->boundary_id)) // the surface on the face
                  {
                    values[0] += T / 0.5;
                    b += T / 0.5 * surface_pressure_at(c, -1, 0.5);
                  }
                continue; // solid wall: no flux
              }
            if (hanging_face_is_fluid(table, *f, c))
              {
                // The consistent flux of a hanging face: T_C (p_C - mean of
                // the fine p)^2 in the energy, T_C = A_C / d, so that linear
                // pressures see no spurious tangential flux.
                const unsigned int n_fine = f->group_end - f->group_begin;
                const double       T_C =
                  k * (f->area * n_fine / f->distance);
                const double       w      = 1. / n_fine;
                if (f->relation == 2) // the coarse cell, once per face
                  {
                    if (static_cast<unsigned int>(f->neighbor) !=
                        table.group_cells[f->group_begin])
                      continue;
                    values[0] += T_C;
                    for (unsigned int g = f->group_begin; g < f->group_end; ++g)
                      {
                        columns.push_back(global_index[table.group_cells[g]]);
                        values.push_back(-T_C * w);
                      }
                  }
                else // a fine cell
                  {
                    columns.push_back(global_index[f->neighbor]);
                    values.push_back(-T_C * w);
                    for (unsigned int g = f->group_begin; g < f->group_end; ++g)
                      {
                        columns.push_back(global_index[table.group_cells[g]]);
                        values.push_back(T_C * w * w);
                      }
                  }
                continue;
              }
            if (fluid[f->neighbor])
              {
                const int column = global_index[f->neighbor];
                values[0] += T;
                columns.push_back(column);
                values.push_back(-T);
              }
            else
              {
                const double t =
                  theta(level_set.phi[c], level_set.phi[f->neighbor]);
                values[0] += T / t;
                b += T / t * surface_pressure_at(c, f->neighbor, t);
              }
          }
        merge_duplicates(columns, values);
        matrix.set(row, columns.size(), columns.data(), values.data());
        rhs(row)      = b;
        solution(row) = pressure[c]; // the last solve's, the warm start
      }
    matrix.compress(VectorOperation::insert);
    rhs.compress(VectorOperation::insert);
    solution.compress(VectorOperation::insert);
    assembly_time += timer.wall_time();
    phase.reset();

    timer.restart();
    const auto set_up_preconditioner = [&]() {
      Timer      setup_timer;
      PhaseTimer setup_phase(timer_output, "AMG set-up");
      if (use_amg)
        {
          auto amg = std::make_unique<TrilinosWrappers::PreconditionAMG>();
          TrilinosWrappers::PreconditionAMG::AdditionalData data;
          data.elliptic              = true;
          data.higher_order_elements = false;
          data.smoother_sweeps       = 1;
          // The kept hierarchy is recomputed on the new matrix every step
          // (reinit below); with Chebyshev smoothing such a recomputed
          // hierarchy still failed CG most steps of the dam break, with
          // symmetric Gauss-Seidel it needs 7 iterations (one sweep; 6 with
          // two, which cost a third more) where a new one needed 9 with
          // Chebyshev.
          data.smoother_type = "symmetric Gauss-Seidel";
          data.aggregation_threshold = 0.02;
          amg->initialize(matrix, data);
          preconditioner = std::move(amg);
        }
      else
        {
          auto jacobi =
            std::make_unique<TrilinosWrappers::PreconditionJacobi>();
          jacobi->initialize(matrix);
          preconditioner = std::move(jacobi);
        }
      ++n_setups;
      setup_time += setup_timer.wall_time();
    };
    // The hierarchy is built anew with the superset. While the superset
    // stays, its aggregates are kept and the rest (the prolongation, the
    // coarse matrices, the smoothers) recomputed from the present matrix
    // (ML's ReComputePreconditioner): a hierarchy kept as it was is only as
    // good as the matrix it was built from, since the ghost-fluid diagonal
    // T / theta and the cells that became fluid change the matrix, and
    // benchmarks/pressure_solve found CG diverging with it. A recomputed
    // hierarchy still gets a budget of 2 x + 10 the iterations of the
    // first solve after the set-up; past it, it is built anew and the solve
    // repeated, and it is built anew for the next step once CG needs more
    // than 1.5 x + 5. Jacobi (the diagonal, which changes every step) is
    // set up for every solve.
    bool reused =
      use_amg && same_superset && reuse_preconditioner && preconditioner &&
      !rebuild_next;
    if (!reused)
      set_up_preconditioner();
    else
      {
        Timer      setup_timer;
        PhaseTimer setup_phase(timer_output, "AMG set-up");
        static_cast<TrilinosWrappers::PreconditionAMG &>(*preconditioner)
          .reinit();
        ++n_recomputes;
        setup_time += setup_timer.wall_time();
      }
    rebuild_next = false;

    const double rhs_norm   = rhs.l2_norm();
    unsigned int iterations = 0;
    const auto   cg_solve   = [&](const unsigned int limit) {
      SolverControl                           control(limit,
                            relative_tolerance * rhs_norm,
                            /*log_history=*/false,
                            /*log_result=*/false);
      SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
      cg.solve(matrix, solution, rhs, *preconditioner);
      return control.last_step();
    };
    Timer cg_timer;
    phase.emplace(timer_output, "CG");
    if (rhs_norm > 0)
      {
        const TrilinosWrappers::MPI::Vector start = solution;
        try
          {
            iterations =
              cg_solve(reused ? std::min(maximum_iterations,
                                         2 * iterations_after_setup + 10)
                              : maximum_iterations);
          }
        catch (const SolverControl::NoConvergence &e)
          {
            if (!reused)
              throw_not_converged(n_global_fluid,
                                  e.last_step,
                                  e.last_residual,
                                  relative_tolerance * rhs_norm);
            cg_time += cg_timer.wall_time();
            phase.reset();
            set_up_preconditioner();
            phase.emplace(timer_output, "CG");
            cg_timer.restart();
            solution = start;
            reused   = false;
            try
              {
                iterations = cg_solve(maximum_iterations);
              }
            catch (const SolverControl::NoConvergence &e2)
              {
                throw_not_converged(n_global_fluid,
                                    e2.last_step,
                                    e2.last_residual,
                                    relative_tolerance * rhs_norm);
              }
          }
        if (!reused)
          iterations_after_setup = iterations;
        else if (iterations > 1.5 * iterations_after_setup + 5)
          rebuild_next = true;
      }
    else
      solution = 0;
    cg_time += cg_timer.wall_time();
    phase.reset();

    clear_pressure();
    for (const unsigned int c : level_set.owned_region)
      if (fluid[c])
        pressure[c] = solution(global_index[c]);
    table.exchange_to_ghosts(pressure);

    last_iterations = iterations;
    total_iterations += iterations;
    total_fluid_cells += n_global_fluid;
    ++n_solves;
    return iterations;
  }

  template <int dim>
  unsigned int
  PressurePoissonProblem<dim>::solve_residual(
    const CellTable<dim>      &table,
    const LevelSet<dim>       &level_set,
    const std::vector<double> &laplacian,
    std::vector<double>       &result)
  {
    Timer      cg_timer;
    PhaseTimer phase(timer_output, "CG");
    // No fluid at the last solve(), which then built no matrix.
    if (n_global_fluid_cells == 0 || global_index.size() != table.n_cells() ||
        matrix.m() == 0 || !preconditioner)
      return 0;
    for (const unsigned int c : level_set.owned_region)
      {
        const int row = global_index[c];
        if (row < 0)
          continue;
        double b = 0;
        if (fluid[c])
          {
            double volume = 1;
            for (unsigned int d = 0; d < dim; ++d)
              volume *= table.extents[c][d];
            b = -volume * laplacian[c];
          }
        rhs(row) = b;
      }
    // From zero, not from the last step's: a resumed run (which does not
    // keep it) and one refined in between solve the same.
    solution = 0;
    rhs.compress(VectorOperation::insert);
    const double rhs_norm   = rhs.l2_norm();
    unsigned int iterations = 0;
    if (rhs_norm > 0)
      {
        SolverControl control(maximum_iterations,
                              relative_tolerance * rhs_norm,
                              /*log_history=*/false,
                              /*log_result=*/false);
        SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
        try
          {
            cg.solve(matrix, solution, rhs, *preconditioner);
          }
        catch (const SolverControl::NoConvergence &e)
          {
            throw_not_converged(n_global_fluid_cells,
                                e.last_step,
                                e.last_residual,
                                relative_tolerance * rhs_norm);
          }
        iterations = control.last_step();
      }
    else
      solution = 0;
    for (const unsigned int c : level_set.owned_region)
      if (fluid[c])
        result[c] = rhs_norm > 0 ? solution(global_index[c]) : 0.;
    table.exchange_to_ghosts(result);
    residual_iterations += iterations;
    ++n_residual_solves;
    cg_time += cg_timer.wall_time();
    return iterations;
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::save(SavedState &state) const
  {
    state.set("pressure_assembly_time", assembly_time);
    state.set("pressure_setup_time", setup_time);
    state.set("pressure_cg_time", cg_time);
    state.set("pressure_total_iterations", total_iterations);
    state.set("pressure_total_fluid_cells", total_fluid_cells);
    state.set("pressure_n_solves", n_solves);
    state.set("pressure_n_setups", n_setups);
    state.set("pressure_n_supersets", n_supersets);
    state.set("pressure_n_recomputes", n_recomputes);
    state.set("pressure_last_iterations", last_iterations);
    state.set("pressure_residual_iterations", residual_iterations);
    state.set("pressure_n_residual_solves", n_residual_solves);
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::load(const SavedState &state)
  {
    assembly_time     = state.get("pressure_assembly_time");
    setup_time        = state.get("pressure_setup_time");
    cg_time           = state.get("pressure_cg_time");
    const unsigned int most = std::numeric_limits<unsigned int>::max();
    total_iterations  = state.get_count("pressure_total_iterations");
    total_fluid_cells = state.get_count("pressure_total_fluid_cells");
    n_solves          = state.get_count("pressure_n_solves", most);
    n_setups          = state.get_count("pressure_n_setups", most);
    n_supersets       = state.get_count("pressure_n_supersets", most);
    n_recomputes      = state.get_count("pressure_n_recomputes", most);
    last_iterations   = state.get_count("pressure_last_iterations", most);
    // Checkpoints from before the split projection have none.
    if (state.has("pressure_n_residual_solves"))
      {
        residual_iterations = state.get_count("pressure_residual_iterations");
        n_residual_solves =
          state.get_count("pressure_n_residual_solves", most);
      }
  }

  template <int dim>
  void
  PressurePoissonProblem<dim>::reset_preconditioner()
  {
    preconditioner.reset();
    global_index.clear();
    fill_generation = ~0u;
    rebuild_next           = false;
    iterations_after_setup = 0;
  }

  template class PressurePoissonProblem<1>;
  template class PressurePoissonProblem<2>;
  template class PressurePoissonProblem<3>;
} // namespace impm
