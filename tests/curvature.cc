// The mean curvature of the free surface (Curvature, seed 1 eq. 37-39)
// against the exact curvature of circles (1/R) and spheres (2/R): the level
// set is the exact signed distance |x - c| - R at the cell centres, the
// surface points are the ghost-fluid crossings theta of the way from the
// fluid to the air centre of every fluid-air face (eq. 40). Printed per
// radius (in cells): the largest, the RMS and the mean (signed) relative
// error of kappa over all crossings. Claims: second order (the largest error
// falls at a rate > 1.8 from 10 to 20 cells), below 2 % from 10 cells on;
// the mean error, which sets a drop's mean Laplace pressure, below 1 % from
// 5 cells on (2-2.6 % at 3); a disc cut in half by a wall (the mirrored
// stencil) and spheres do as well. (The largest error is about (h/R)^2: 12 % at
// 3 cells, 4 % at 5; the 6-term fit of eq. 39 smooths the second derivatives at
// the price of the x^2 y^2 terms it cannot represent.)
#include <deal.II/distributed/tria.h>
#include <deal.II/grid/grid_generator.h>

#include <impm/grid/cell_table.h>
#include <impm/free_surface/curvature.h>
#include <impm/free_surface/level_set.h>
#include <impm/methods/impm/pressure_poisson_problem.h>

#include <cmath>

#include "tests.h"

namespace
{
  /// Largest, RMS and mean relative error of kappa over the crossings.
  template <int dim>
  std::array<double, 3>
  errors(const unsigned int n_cells,
         const double       radius_in_cells,
         const bool         on_wall)
  {
    parallel::distributed::Triangulation<dim> tria(MPI_COMM_WORLD);
    GridGenerator::subdivided_hyper_cube(tria, n_cells, 0, 1, true);
    const double h = 1. / n_cells;
    const double R = radius_in_cells * h;
    Point<dim>   centre;
    for (unsigned int d = 0; d < dim; ++d)
      centre[d] = 0.5 + (0.13 + 0.07 * d) * h; // off the grid lines
    if (on_wall)
      centre[0] = 0;
    const double exact = (dim - 1) / R;

    impm::CellTable<dim> table;
    table.update(tria);
    impm::LevelSet<dim> level_set;
    level_set.phi.resize(table.n_cells());
    level_set.type.resize(table.n_cells());
    for (unsigned int c = 0; c < table.n_cells(); ++c) // the whole grid
      if (table.relevant[c])
        level_set.region.push_back(c);
    level_set.owned_region = table.owned_cells;
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      {
        level_set.phi[c] = (table.centres[c] - centre).norm() - R;
        level_set.type[c] =
          level_set.phi[c] < 0 ? impm::CellType::fluid : impm::CellType::air;
      }
    impm::Curvature<dim> curvature;
    curvature.compute(table, level_set);

    double       largest = 0, sum2 = 0, sum = 0;
    unsigned int count = 0;
    for (const unsigned int c : table.owned_cells)
      if (level_set.type[c] == impm::CellType::fluid)
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          if (f->neighbor >= 0 &&
              level_set.type[f->neighbor] == impm::CellType::air)
            {
              const double t = impm::PressurePoissonProblem<dim>::theta(
                level_set.phi[c],
                level_set.phi[f->neighbor]);
              const double e =
                (curvature.at_crossing(c, f->neighbor, t) - exact) / exact;
              largest = std::max(largest, std::abs(e));
              sum += e;
              sum2 += e * e;
              ++count;
            }
    largest = Utilities::MPI::max(largest, MPI_COMM_WORLD);
    sum2    = Utilities::MPI::sum(sum2, MPI_COMM_WORLD);
    sum     = Utilities::MPI::sum(sum, MPI_COMM_WORLD);
    count   = Utilities::MPI::sum(count, MPI_COMM_WORLD);
    return {{largest, std::sqrt(sum2 / count), sum / count}};
  }

  template <int dim>
  void
  run(const std::vector<double> &radii, const bool on_wall)
  {
    double previous = 0, rate = 0;
    bool   below = true, mean_below = true;
    for (const double r : radii)
      {
        const unsigned int n_cells =
          2 * static_cast<unsigned int>(std::ceil(r)) + 6;
        const auto [largest, rms, mean] = errors<dim>(n_cells, r, on_wall);
        deallog << dim << "D" << (on_wall ? " on a wall" : "") << " R = " << r
                << " cells: largest error " << std::setprecision(2)
                << std::scientific << largest << ", RMS " << rms << ", mean "
                << mean << std::defaultfloat << std::setprecision(8)
                << std::endl;
        if (r >= 10)
          below &= largest < 0.02;
        if (r >= 5)
          mean_below &= std::abs(mean) < 0.01;
        if (previous > 0)
          rate = std::log(previous / largest) / std::log(r / (r / 2));
        previous = largest;
      }
    deallog << dim << "D" << (on_wall ? " on a wall" : "")
            << ": largest error < 2 % from 10 cells: " << yes_no(below)
            << ", mean error < 1 % from 5 cells: " << yes_no(mean_below)
            << ", rate from 10 to 20 cells > 1.8: " << yes_no(rate > 1.8)
            << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  run<2>({3, 5, 10, 20}, false);
  run<2>({3, 5, 10, 20}, true);
  run<3>({3, 5, 10, 20}, false);
}
