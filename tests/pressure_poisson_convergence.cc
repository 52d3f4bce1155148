// The cell-centred pressure Poisson problem (PressurePoissonProblem) against
// a manufactured solution with a Dirichlet free surface (seed 1 eq. 28-32,
// 40-41): the fluid is the disc |x - c| < R in the unit square, whose walls
// are solid (no flux), and
//
//   p = (R^2 - r^2) e^x,   laplacian p = e^x (R^2 - r^2 - 4 - 4 (x - 1/2)),
//
// vanishes on the surface (p_fs = 0). The level set is the exact signed
// distance. Printed: the L2 error over the fluid and the largest error over
// the cells away from the surface (no air neighbour), and the convergence
// rates between grids of 16 .. 256 cells per side: second order is the claim
// (rate > 1.7 from 32 cells on; the ghost-fluid rows of Gibou et al. 2002
// make the error wander with the cut positions, so single steps vary), for
// the L2 error on uniform grids and on grids refined once where x > 1/2
// (hanging faces across the fluid and the surface), and for the largest
// interior error on uniform grids. On the refined grids the largest error
// is erratic: where a hanging face crosses the surface its subfaces fall
// back to two-point fluxes, which are not consistent (a known weak point).
#include <deal.II/distributed/tria.h>
#include <deal.II/grid/grid_generator.h>

#include <impm/grid/cell_table.h>
#include <impm/free_surface/level_set.h>
#include <impm/methods/impm/pressure_poisson_problem.h>

#include <cmath>

#include "tests.h"

namespace
{
  const double   R = 0.35;
  const Point<2> centre(0.5, 0.5);
  double
  exact(const Point<2> &x)
  {
    return (R * R - (x - centre).norm_square()) * std::exp(x[0]);
  }
  double
  laplacian(const Point<2> &x)
  {
    return std::exp(x[0]) *
           (R * R - (x - centre).norm_square() - 4 - 4 * (x[0] - 0.5));
  }

  std::pair<double, double>
  errors(const unsigned int n_refinements, const bool locally_refined)
  {
    parallel::distributed::Triangulation<2> tria(MPI_COMM_WORLD);
    GridGenerator::hyper_cube(tria, 0, 1, /*colorize=*/true);
    tria.refine_global(n_refinements);
    if (locally_refined)
      {
        for (const auto &cell : tria.active_cell_iterators())
          if (cell->is_locally_owned() && cell->center()[0] > 0.5)
            cell->set_refine_flag();
        tria.execute_coarsening_and_refinement();
      }
    impm::CellTable<2> table;
    table.update(tria);
    impm::LevelSet<2> level_set;
    level_set.phi.resize(table.n_cells());
    level_set.type.resize(table.n_cells());
    for (unsigned int c = 0; c < table.n_cells(); ++c) // the whole grid
      if (table.relevant[c])
        level_set.region.push_back(c);
    level_set.owned_region = table.owned_cells;
    std::vector<double> rhs(table.n_cells());
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      {
        level_set.phi[c] = (table.centres[c] - centre).norm() - R;
        level_set.type[c] =
          level_set.phi[c] < 0 ? impm::CellType::fluid : impm::CellType::air;
        rhs[c] = laplacian(table.centres[c]);
      }
    impm::PressurePoissonProblem<2> problem;
    problem.boundary_types.fill(impm::BoundaryType::free_slip);
    problem.relative_tolerance = 1e-13;
    problem.solve(table, level_set, rhs);

    double interior = 0, sum2 = 0, volume = 0;
    for (const unsigned int c : table.owned_cells)
      {
        if (level_set.type[c] != impm::CellType::fluid)
          continue;
        const double e =
          std::abs(problem.pressure[c] - exact(table.centres[c]));
        const double V = table.extents[c][0] * table.extents[c][1];
        sum2 += e * e * V;
        volume += V;
        if (level_set.interior_fluid(table, c))
          interior = std::max(interior, e);
      }
    // The L2 norm over the fluid, and the largest error away from the
    // surface.
    return {std::sqrt(Utilities::MPI::sum(sum2, MPI_COMM_WORLD) /
                      Utilities::MPI::sum(volume, MPI_COMM_WORLD)),
            Utilities::MPI::max(interior, MPI_COMM_WORLD)};
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  deallog << std::setprecision(3);
  for (const bool refined : {false, true})
    {
      deallog << (refined ? "refined where x > 1/2" : "uniform") << std::endl;
      std::pair<double, double> previous;
      for (unsigned int k = 4; k <= 8; ++k)
        {
          const auto e = errors(k, refined);
          deallog << "cells per side " << (1u << k) << ": L2 error " << e.first
                  << ", max error away from the surface " << e.second;
          if (k > 4)
            {
              const double rate_all = std::log2(previous.first / e.first);
              const double rate_in  = std::log2(previous.second / e.second);
              deallog << ", rates " << std::setprecision(2) << rate_all << " "
                      << rate_in << std::setprecision(3);
              if (k > 5)
                deallog << ", L2 second order: " << yes_no(rate_all > 1.7);
              if (k > 5 && !refined)
                deallog << ", max second order: " << yes_no(rate_in > 1.7);
            }
          deallog << std::endl;
          previous = e;
        }
    }
}
