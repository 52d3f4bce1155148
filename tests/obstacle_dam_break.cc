// A dam break onto an obstacle (iMPM, 2D; doc/geometry.md): a 1.6 x 0.6 m
// free-slip tank of 0.02 m cells, a water column 0.4 x 0.4 m at the Left
// wall, and Grid/Obstacle = a block 0.1 x 0.12 m on the floor at x = 0.8 m
// (no slip). The front reaches the block at about 0.3 s and the water runs
// over it. The run is repeated to t = 0.2, 0.4, 0.6 and 0.8 s (the same
// steps each time) and checked at each end against the obstacle's
// definition:
// - no point lies in a solid cell, and every point lies in the closed box
//   of the cell that holds it (so none inside the obstacle);
// - the mass is conserved exactly;
// - the water pushes the block along +x once it has reached it (`force on
//   obstacle`, its mean over the output times since), and some points
//   were stopped at its wall.
// Then the same scene on an adaptive grid (Maximum level 1, Minimum level
// -2: coarse air and deep water) with a free-slip obstacle, with the same
// checks and: no cell of the obstacle, and no box cell touching it, is
// coarser than Cell size (the staircase stays the Cell size's). Then a
// cylinder on the floor (radius 0.09 m, off the Cell size's lattice) with
// Criterion = free surface, obstacle and Maximum level 2: its staircase is
// that of the 0.005 m cells, checked at t = 0.4 and 0.6 s as above and:
// no box cell within a fine cell of it is coarser than those (the
// staircase's level); the water on the floor stands at the cylinder's foot
// (the front within a Cell size before x = 0.76 m, where its staircase
// begins on the floor). Run on 1 and 2 ranks with the same expected output
// (the front, which the ranks share to the pressure solve's tolerance,
// 1e-5 after the run-over, with 4 digits).
#include <deal.II/base/mpi.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/particles/material_points.h>

#include <cmath>
#include <iomanip>

#include "tests.h"

namespace
{
  const std::string scene = R"(
set Dimension = 2
set Method    = iMPM
set End time  = 0.8
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 1.6, 0.6
  set Cell size    = 0.02
  subsection Boundary
    set Left   = free slip
    set Right  = free slip
    set Bottom = free slip
    set Top    = free slip
  end
  subsection Obstacle
    set Function expression = x > 0.8 && x < 0.9 && y < 0.12 ? 1 : 0
    set Boundary type       = no slip
  end
end
subsection Material
  set Model     = Newtonian fluid
  set Density   = 1000
  set Viscosity = 1e-3
end
subsection Material points
  set Particles per cell = 2
  subsection Region
    set Function expression = (x < 0.4 && y < 0.4) ? 1 : 0
  end
end
subsection Gravity
  set Vector = 0, -9.81
end
subsection Postprocess
  set Output interval        = 0.1
  set Output format          = none
  set List of postprocessors = front position, fluid statistics, force on obstacle
end
)";

  /// With @p foot > 0, the front is checked to stand at the obstacle's
  /// foot (within a cell of @p foot) rather than printed.
  void
  run_and_check(const std::string &prm,
                const std::string &name,
                const double       end_time,
                const double       foot = 0)
  {
    std::ostringstream progress;
    auto               sim = make_simulator<2>(
      with(prm,
           "set End time  = 0.8",
           "set End time  = " + std::to_string(end_time)),
      name,
      progress);
    sim->run();
    const auto    &grid = sim->get_grid();
    const MPI_Comm comm = grid.communicator;

    unsigned int in_solid = 0, outside_cell = 0;
    for (const auto &p : sim->get_points().handler)
      {
        const auto &cell = p.get_surrounding_cell();
        in_solid += grid.is_solid(cell);
        for (unsigned int d = 0; d < 2; ++d)
          outside_cell += p.get_location()[d] < cell->vertex(0)[d] ||
                          p.get_location()[d] > cell->vertex(3)[d];
      }
    const unsigned long long stopped =
      Utilities::MPI::sum(sim->get_points().n_stopped_at_obstacle, comm);
    deallog << "t = " << end_time << ": points in solid cells "
            << Utilities::MPI::sum(in_solid, comm)
            << ", outside their cell's box "
            << Utilities::MPI::sum(outside_cell, comm)
            << "; stopped at the obstacle's wall: "
            << (stopped > 0 ? "some" : "none") << std::endl;

    const auto &rows    = sim->get_statistics().rows();
    const auto &columns = sim->get_statistics().columns();
    for (unsigned int i = 0; i < columns.size(); ++i)
      {
        if (columns[i] == "total_mass")
          deallog << "  mass at the start " << rows.front()[i]
                  << ", at the end " << rows.back()[i] << std::endl;
        if (columns[i] == "front_position")
          {
            if (foot > 0)
              deallog << "  front at the obstacle's foot, " << foot - 0.02
                      << " to " << foot << " m: "
                      << (rows.back()[i] > foot - 0.02 &&
                              rows.back()[i] <= foot + 1e-9 ?
                            "yes" :
                            "no")
                      << std::endl;
            else
              deallog << "  front " << std::setprecision(4) << rows.back()[i]
                      << std::endl;
          }
        if (columns[i] == "obstacle_force_x")
          {
            // The mean over the output times since the water reached it
            // (the force of a single time swings with the waves).
            double       sum = 0;
            unsigned int n   = 0;
            for (const auto &row : rows)
              if (row[i] != 0 || n > 0)
                sum += row[i], ++n;
            deallog << "  mean force on the obstacle along x "
                    << (sum > 0 ? "> 0" : (sum < 0 ? "< 0" : "0"))
                    << std::endl;
          }
      }

    // The staircase: obstacle cells at Cell size or finer, the box cells
    // beside them at the staircase's level (Cell size, or the finest with
    // Criterion = obstacle) or finer.
    auto &table = sim->get_cells();
    table.update(grid);
    const int    staircase       = grid.obstacle.levels;
    unsigned int coarse_obstacle = 0, coarse_beside = 0;
    for (const unsigned int s : table.owned_solid_cells)
      if (grid.is_obstacle(table.cells[s]))
        {
          coarse_obstacle += grid.refinement_level(table.cells[s]) < 0;
          for (auto k = table.solid_contacts_begin(s);
               k != table.solid_contacts_end(s);
               ++k)
            coarse_beside +=
              grid.refinement_level(table.cells[*k]) < staircase;
        }
    deallog << "  obstacle cells coarser than Cell size "
            << Utilities::MPI::sum(coarse_obstacle, comm)
            << ", box cells beside them coarser than its staircase "
            << Utilities::MPI::sum(coarse_beside, comm) << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  for (const double t : {0.2, 0.4, 0.6, 0.8})
    run_and_check(scene, "obstacle_dam_break", t);
  std::string adaptive =
    with(scene,
         "    set Boundary type       = no slip\n",
         "    set Boundary type       = free slip\n"
         "  end\n"
         "  subsection Adaptive refinement\n"
         "    set Enabled       = true\n"
         "    set Maximum level = 1\n"
         "    set Minimum level = -2\n");
  deallog << "adaptive, free slip:" << std::endl;
  for (const double t : {0.2, 0.4, 0.6, 0.8})
    run_and_check(adaptive, "obstacle_dam_break_adaptive", t);
  const std::string cylinder =
    with(with(adaptive,
              "x > 0.8 && x < 0.9 && y < 0.12 ? 1 : 0",
              "(x - 0.85)^2 + y^2 < 0.09^2 ? 1 : 0"),
         "    set Maximum level = 1\n",
         "    set Maximum level = 2\n"
         "    set Criterion     = free surface, obstacle\n");
  deallog << "a cylinder, its staircase at Maximum level 2:" << std::endl;
  // The foot: the first fine cell (0.005 m) of the staircase on the floor,
  // whose centre (x, 0.0025) lies in the circle, begins at x = 0.76.
  for (const double t : {0.4, 0.6})
    run_and_check(cylinder, "obstacle_dam_break_cylinder", t, 0.76);
}
