#include <deal.II/base/mpi.h>

#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/lapack_full_matrix.h>

#include <impm/core/exceptions.h>
#include <impm/core/file_tools.h>
#include <impm/particles/shape_functions.h>
#include <impm/critical_time_step/stability_analysis.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <iomanip>

namespace impm
{
  template <int dim>
  void
  StabilityAnalysis<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Stability analysis");
    prm.declare_entry("Scheme",
                      "USL",
                      Patterns::Selection("USL|MUSL"),
                      "The scheme whose exact critical time step is computed "
                      "(USF equals MUSL under the moving-mesh assumption, "
                      "seed 2 eq. 50).");
    prm.declare_entry(
      "Particle parent coordinates",
      "",
      Patterns::List(Patterns::Double(-1, 1), 0),
      "One material point per cell, cells ordered with x fastest: its parent "
      "coordinate xi in [-1, 1] in 1D, 'xi eta' pairs in 2D (comma "
      "separated, so 2 numbers per cell).");
    prm.declare_entry("Swept particle",
                      "0",
                      Patterns::Integer(0),
                      "Index of the point whose xi is swept.");
    prm.declare_entry("Sweep from",
                      "-0.99",
                      Patterns::Double(-1, 1),
                      "First xi of the sweep, in [-1, 1].");
    prm.declare_entry("Sweep to",
                      "0.99",
                      Patterns::Double(-1, 1),
                      "Last xi of the sweep, in [-1, 1].");
    prm.declare_entry("Sweep points",
                      "199",
                      Patterns::Integer(1),
                      "Number of xi values, evenly spaced.");
    prm.declare_entry(
      "Nodal masses",
      "full",
      Patterns::Selection("full|partial"),
      "Nodal masses of the two-cell formula: full (fully reconstructed, all "
      "points of the nodes' support) or partial (the pair's points only); "
      "seed 2 section 5.1.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  StabilityAnalysis<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Stability analysis");
    musl = prm.get("Scheme") == "MUSL";
    parent_coordinates.clear();
    for (const auto &v :
         Utilities::split_string_list(prm.get("Particle parent coordinates")))
      parent_coordinates.push_back(Utilities::string_to_double(v));
    swept_particle      = prm.get_integer("Swept particle");
    sweep_from          = prm.get_double("Sweep from");
    sweep_to            = prm.get_double("Sweep to");
    sweep_points        = prm.get_integer("Sweep points");
    fully_reconstructed = prm.get("Nodal masses") == "full";
    prm.leave_subsection();
    if (dim == 3)
      throw InputError("Mode = stability analysis supports Dimension = 1 and "
                       "2 (seed 2 section 5.1-5.2), not 3.");
  }

  template <int dim>
  double
  StabilityAnalysis<dim>::exact_critical_time_step(
    const BackgroundGrid<dim> &grid,
    const MaterialPoints<dim> &points,
    const LinearElastic<dim>  &material,
    const bool                 musl)
  {
    using Props                       = ParticleProperties<dim>;
    constexpr unsigned int n_vertices = Q1Shape<dim>::n;
    const unsigned int     n_dofs     = grid.dof_handler.n_dofs();
    const unsigned int     n_local    = grid.fe.n_dofs_per_cell();

    // Isotropic elasticity (plane strain in 2D; 2 mu = E in 1D).
    const double lambda = material.lambda, mu = material.mu;

    FullMatrix<double>                   K(n_dofs, n_dofs), Q(n_dofs, n_dofs);
    std::vector<double>                  M(n_dofs, 0.);
    std::vector<types::global_dof_index> dofs(n_local);
    Q1Shape<dim>                         shape;
    for (const auto &cell : grid.dof_handler.active_cell_iterators())
      {
        if (points.handler.n_particles_in_cell(cell) == 0)
          continue;
        cell->get_dof_indices(dofs);
        const Tensor<1, dim> extent =
          cell->vertex(n_vertices - 1) - cell->vertex(0);
        std::array<double, dim> inverse_h;
        for (unsigned int d = 0; d < dim; ++d)
          inverse_h[d] = 1. / extent[d];
        for (const auto &particle : points.handler.particles_in_cell(cell))
          {
            const auto   props = particle.get_properties();
            const double m_p = props[Props::mass], V_p = props[Props::volume];
            shape.evaluate(particle.get_reference_location(), inverse_h);
            // K_IJ^ab = V_p (lambda dN_I/dx_a dN_J/dx_b + mu dN_I/dx_b
            //   dN_J/dx_a + mu delta_ab grad N_I . grad N_J)   (eq. 35)
            for (unsigned int v = 0; v < n_vertices; ++v)
              for (unsigned int a = 0; a < dim; ++a)
                {
                  const auto i = dofs[grid.local_dof[v][a]];
                  M[i] += m_p * shape.value[v]; // eq. 40
                  for (unsigned int w = 0; w < n_vertices; ++w)
                    {
                      double dot = 0;
                      for (unsigned int d = 0; d < dim; ++d)
                        dot += shape.gradient[d][v] * shape.gradient[d][w];
                      for (unsigned int b = 0; b < dim; ++b)
                        {
                          const auto j = dofs[grid.local_dof[w][b]];
                          K(i, j) += V_p * (lambda * shape.gradient[a][v] *
                                              shape.gradient[b][w] +
                                            mu * shape.gradient[b][v] *
                                              shape.gradient[a][w] +
                                            (a == b ? mu * dot : 0.));
                        }
                      if (musl)
                        Q(i, dofs[grid.local_dof[w][a]]) +=
                          m_p * shape.value[v] * shape.value[w];
                    }
                }
          }
      }

    // The degrees of freedom the grid update integrates.
    std::vector<unsigned int> free;
    for (unsigned int i = 0; i < n_dofs; ++i)
      if (M[i] > 0 && !grid.velocity_constraints.is_constrained(i))
        free.push_back(i);
    const unsigned int n = free.size();
    if (n == 0)
      return std::numeric_limits<double>::infinity();

    // USL: M^-1/2 K M^-1/2. MUSL: M^-1 K_eq = M^-1 Q M^-1 K (eq. 57 with
    // N** N*^T = Q M^-1), similar to S_Q S_K with S_X = M^-1/2 X M^-1/2.
    LAPACKFullMatrix<double> S_K(n, n);
    for (unsigned int r = 0; r < n; ++r)
      for (unsigned int c = 0; c < n; ++c)
        S_K(r, c) = K(free[r], free[c]) / std::sqrt(M[free[r]] * M[free[c]]);
    LAPACKFullMatrix<double> A(n, n);
    if (musl)
      {
        LAPACKFullMatrix<double> S_Q(n, n);
        for (unsigned int r = 0; r < n; ++r)
          for (unsigned int c = 0; c < n; ++c)
            S_Q(r, c) =
              Q(free[r], free[c]) / std::sqrt(M[free[r]] * M[free[c]]);
        S_Q.mmult(A, S_K);
      }
    else
      A = S_K;
    A.compute_eigenvalues();
    double lambda_max = 0;
    for (unsigned int i = 0; i < n; ++i)
      lambda_max = std::max(lambda_max, A.eigenvalue(i).real());
    return lambda_max > 0 ? 2. / std::sqrt(lambda_max)
                          : std::numeric_limits<double>::infinity();
  }

  template <int dim>
  void
  StabilityAnalysis<dim>::run(const BackgroundGrid<dim> &grid,
                              const Bodies<dim>         &bodies,
                              const std::string         &output_directory,
                              std::ostream              &progress_stream) const
  {
    // The Simulator checked: one linear elastic body.
    const auto &material = dynamic_cast<const LinearElastic<dim> &>(bodies[0]);
    if (Utilities::MPI::n_mpi_processes(grid.communicator) != 1)
      throw InputError(
        "Mode = stability analysis runs on one MPI rank; it "
        "was started on " +
        std::to_string(Utilities::MPI::n_mpi_processes(grid.communicator)) +
        ".");
    // Cells with x fastest (then y), as the parent coordinates are listed.
    std::vector<typename Triangulation<dim>::active_cell_iterator> cells;
    for (const auto &cell : grid.get_triangulation().active_cell_iterators())
      if (!grid.is_solid(cell))
        cells.push_back(cell);
    std::sort(cells.begin(), cells.end(), [](const auto &a, const auto &b) {
      const Point<dim> pa = a->center(), pb = b->center();
      for (int d = dim - 1; d >= 0; --d)
        if (std::abs(pa[d] - pb[d]) > 1e-12 * std::abs(pa[d] + pb[d]) + 1e-300)
          return pa[d] < pb[d];
      return false;
    });
    if (parent_coordinates.size() != dim * cells.size())
      throw InputError(
        "Stability analysis/Particle parent coordinates has " +
        std::to_string(parent_coordinates.size()) + " numbers; the grid has " +
        std::to_string(cells.size()) + " cells, so it needs " +
        std::to_string(dim * cells.size()) +
        (dim == 1 ? " (one xi per cell)." : " (one xi, eta pair per cell)."));
    if (swept_particle >= cells.size())
      throw InputError("Stability analysis/Swept particle = " +
                       std::to_string(swept_particle) + " is not below the " +
                       std::to_string(cells.size()) + " points.");

    using Props = ParticleProperties<dim>;
    CriticalTimeStep<dim>              formulas;
    std::vector<std::array<double, 5>> rows;
    for (unsigned int k = 0; k < sweep_points; ++k)
      {
        const double xi =
          sweep_points == 1
            ? sweep_from
            : sweep_from + (sweep_to - sweep_from) * k / (sweep_points - 1);
        // Particle mass: Density x cell volume, one point per cell.
        MaterialPoints<dim> points;
        points.handler.initialize(grid.get_triangulation(),
                                  grid.mapping,
                                  Props::n_properties);
        std::vector<double> properties(Props::n_properties, 0.);
        for (unsigned int c = 0; c < cells.size(); ++c)
          {
            Point<dim> reference;
            for (unsigned int d = 0; d < dim; ++d)
              reference[d] = (1. + (c == swept_particle && d == 0
                                      ? xi
                                      : parent_coordinates[dim * c + d])) /
                             2.;
            const Point<dim> position =
              grid.mapping.transform_unit_to_real_cell(cells[c], reference);
            properties[Props::mass]   = material.density * cells[c]->measure();
            properties[Props::volume] = cells[c]->measure();
            points.handler.insert_particle(position,
                                           reference,
                                           c,
                                           cells[c],
                                           make_array_view(properties));
          }
        points.handler.update_cached_numbers();

        const double original =
          formulas.critical_time_step(grid,
                                      points,
                                      bodies,
                                      CriticalTimeStepFormula::original,
                                      musl,
                                      false);
        const double exact =
          exact_critical_time_step(grid, points, material, musl);
        const double one_cell =
          formulas.critical_time_step(grid,
                                      points,
                                      bodies,
                                      CriticalTimeStepFormula::one_cell,
                                      musl,
                                      false);
        const double two_cell =
          formulas.critical_time_step(grid,
                                      points,
                                      bodies,
                                      CriticalTimeStepFormula::two_cell,
                                      musl,
                                      fully_reconstructed);
        rows.push_back({{xi,
                         exact / original,
                         1.,
                         one_cell / original,
                         two_cell / original}});
      }

    // A ratio of two infinite (or zero) time steps, e.g. a layout in which
    // no mode oscillates, is undefined: nan, never an infinity.
    static const char *const names[] = {
      "xi", "R_exact", "R_original", "R_one_cell", "R_two_cell"};
    for (auto &row : rows)
      for (unsigned int k = 1; k < row.size(); ++k)
        if (!std::isfinite(row[k]))
          {
            progress_stream << "impm: note: " << names[k] << " at xi = "
                            << row[0]
                            << " is undefined (a critical time step it "
                               "compares is infinite or zero) and written "
                               "as nan."
                            << std::endl;
            row[k] = std::numeric_limits<double>::quiet_NaN();
          }

    // The folder only now, so that bad input leaves nothing behind.
    std::error_code code;
    std::filesystem::create_directories(output_directory, code);
    const std::string path = output_directory + "/stability.csv";
    write_file_atomically(path, [&](std::ostream &out) {
      out << "xi,R_exact,R_original,R_one_cell,R_two_cell\n"
          << std::setprecision(12);
      for (const auto &row : rows)
        out << row[0] << ',' << row[1] << ',' << row[2] << ',' << row[3] << ','
            << row[4] << '\n';
    });
    progress_stream << "impm: stability analysis (" << (musl ? "MUSL" : "USL")
                    << ", " << cells.size() << " cells, " << sweep_points
                    << " positions of point " << swept_particle
                    << ") written to " << path << std::endl;
  }

  template class StabilityAnalysis<1>;
  template class StabilityAnalysis<2>;
  template class StabilityAnalysis<3>;
} // namespace impm
