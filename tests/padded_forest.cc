// The forest of few trees (doc/adaptivity_and_parallel.md): a box whose cell
// counts share no power of two beyond 2 (1.3 m x 0.9 m in cells of 0.05 m,
// 26 x 18) lies in a forest of 4 x 3 trees of 8 x 8 cells, padded beyond the
// box's Right and Top faces with solid cells. An adaptive iMPM dam break
// (Maximum level 1, adapted every step) runs into the Right wall and up it
// to t = 0.45 s, so that the points and the refined band lie along the faces
// the padding borders. Checked, at the end, against the grid's definition:
// - every point lies in the closed box and in a box (not solid) cell;
// - the box cells tile the box: their areas sum to the box's, and their
//   largest upper vertex coordinates are the box's upper corner exactly
//   (the lattice, not the bisection of the trees, places the vertices);
// - no solid cell that touches a box cell is coarser than it (so no box
//   node hangs on a solid cell);
// - the mass is conserved exactly and the front has reached the wall.
// The same scene again with Minimum level = -3 (coarse air and deep water:
// box cells up to the trees' size wherever such a cell lies whole inside
// the box), with the same checks, and some box cells coarser than Cell size.
// Run on 1 and 2 ranks with the same expected output: the grid checks and
// the printed mass and front are the same on any partition.
#include <deal.II/base/mpi.h>

#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>

#include <cmath>

#include "tests.h"

namespace
{
  const std::string scene = R"(
set Dimension = 2
set Method    = iMPM
set End time  = 0.45
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 1.3, 0.9
  set Cell size    = 0.05
  subsection Boundary
    set Left   = free slip
    set Right  = free slip
    set Bottom = free slip
    set Top    = free slip
  end
  subsection Adaptive refinement
    set Enabled       = true
    set Maximum level = 1
    set Interval      = 1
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
    set Function expression = (x < 0.5 && y < 0.5) ? 1 : 0
  end
end
subsection Gravity
  set Vector = 0, -9.81
end
subsection Postprocess
  set Output interval        = 0.05
  set Output format          = none
  set List of postprocessors = front position, fluid statistics
end
)";

  void
  run_and_check(const std::string &prm, const std::string &name)
  {
    std::ostringstream progress;
    auto               sim = make_simulator<2>(prm, name, progress);
    sim->run();

    const auto &grid = sim->get_grid();
    const auto &tria = grid.get_triangulation();
    const MPI_Comm comm = grid.communicator;
    deallog << "trees " << grid.n_trees_per_direction[0] << " x "
            << grid.n_trees_per_direction[1] << " of 2^" << grid.base_level
            << " cells; forest upper corner " << grid.forest_upper_corner
            << std::endl;

    // Points: in the box and in box cells.
    unsigned int outside = 0, in_solid = 0;
    for (const auto &p : sim->get_points().handler)
      {
        outside += !grid.box_contains(p.get_location());
        in_solid += grid.is_solid(p.get_surrounding_cell());
      }
    deallog << "points outside the box: " << Utilities::MPI::sum(outside, comm)
            << ", in solid cells: " << Utilities::MPI::sum(in_solid, comm)
            << std::endl;

    // The box cells tile the box, on the lattice.
    double area = 0;
    Point<2> top;
    unsigned int n_solid = 0;
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned())
        {
          if (grid.is_solid(cell))
            {
              ++n_solid;
              continue;
            }
          area += cell->measure();
          for (unsigned int d = 0; d < 2; ++d)
            top[d] = std::max(top[d], cell->vertex(3)[d]);
        }
    area = Utilities::MPI::sum(area, comm);
    for (unsigned int d = 0; d < 2; ++d)
      top[d] = Utilities::MPI::max(top[d], comm);
    deallog << "box cells " << grid.n_box_cells << " (solid "
            << Utilities::MPI::sum(n_solid, comm) << "); their area "
            << area << " against the box's "
            << (grid.upper_corner[0] - grid.lower_corner[0]) *
                 (grid.upper_corner[1] - grid.lower_corner[1])
            << "; upper vertices at the upper corner exactly: "
            << yes_no(top == grid.upper_corner) << std::endl;

    // No solid cell coarser than a box cell it touches.
    auto &table = sim->get_cells();
    table.update(grid);
    unsigned int coarser = 0, contacts = 0;
    for (const unsigned int s : table.owned_solid_cells)
      for (auto k = table.solid_contacts_begin(s);
           k != table.solid_contacts_end(s);
           ++k)
        {
          ++contacts;
          coarser += table.cells[s]->level() < table.cells[*k]->level();
        }
    deallog << "solid cells touching box cells: contacts "
            << (Utilities::MPI::sum(contacts, comm) > 0 ? "some" : "none")
            << ", coarser than the box cell: "
            << Utilities::MPI::sum(coarser, comm) << std::endl;

    const auto &rows    = sim->get_statistics().rows();
    const auto &columns = sim->get_statistics().columns();
    for (unsigned int i = 0; i < columns.size(); ++i)
      if (columns[i] == "front_position" || columns[i] == "total_mass")
        deallog << columns[i] << " at the start " << rows.front()[i]
                << ", at the end " << rows.back()[i] << std::endl;

    unsigned int coarse = 0;
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned() && !grid.is_solid(cell))
        coarse += grid.refinement_level(cell) < 0;
    deallog << "box cells coarser than Cell size: "
            << (Utilities::MPI::sum(coarse, comm) > 0 ? "some" : "none")
            << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  run_and_check(scene, "padded_forest");
  std::string coarse_air = scene;
  const std::string interval = "    set Interval      = 1\n";
  coarse_air.replace(coarse_air.find(interval),
                     interval.size(),
                     interval + "    set Minimum level = -3\n");
  deallog << "with Minimum level = -3:" << std::endl;
  run_and_check(coarse_air, "padded_forest_coarse_air");
}
