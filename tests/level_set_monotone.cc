// The particle-built level set (LevelSet, doc/incompressible_mpm.md, "The
// level set") is a distance: it grows with the distance from the surface up
// to its caps, 3 finest cell edges in the air and 6 in the fluid, and has no
// rim. The small dam break of tests.h (0.02 m cells) is run to t = 0.3 s, on the
// uniform grid and on an adaptive one (one level finer at the surface, the
// air coarsened to 0.08 m), and phi is checked on every face between two
// cells (owned, or an owned cell and a ghost):
// - |phi_a - phi_b| <= the distance of the centres (a distance function is
//   1-Lipschitz). Before (issue 20 item 12) the region's outside had phi =
//   2 edges while its third layer reached 4.5: jumps of 2.5-2.7 distances
//   across a face (measured); and the first layer's distances, to the points
//   of the vertex neighbours only, jumped by up to 1.13 at a sparse front
//   until the triangle inequality lowered them;
// - -6 <= phi <= 3 finest edges, and the largest phi is 3 (the outside of
//   the region, in this tank).
// Run on 1 and 2 ranks with the same expected output.
#include <deal.II/base/mpi.h>

#include <impm/core/simulator.h>
#include <impm/free_surface/level_set.h>

#include <cmath>
#include <iomanip>

#include "tests.h"

namespace
{
  void
  check(const std::string &name, const std::string &prm, const double h_min)
  {
    std::ostringstream progress;
    auto               sim = make_simulator<2>(prm + R"(
set End time = 0.3
subsection Postprocess
  set Output format          = none
  set List of postprocessors =
end
)",
                                 "run",
                                 progress);
    sim->run();
    impm::SimulationState<2> state{sim->get_grid(), sim->get_points(), 0.};
    sim->get_method().fill_state(state);
    const auto  &table = sim->get_cells();
    const auto  &phi   = state.level_set->phi;
    const double cap   = 3 * h_min;
    double       slope = 0, largest = -1e300, smallest = 1e300;
    for (const unsigned int c : table.owned_cells)
      {
        largest   = std::max(largest, phi[c]);
        smallest  = std::min(smallest, phi[c]);
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          if (f->neighbor >= 0)
            slope = std::max(slope,
                             std::abs(phi[c] - phi[f->neighbor]) / f->distance);
      }
    const MPI_Comm comm = MPI_COMM_WORLD;
    slope               = Utilities::MPI::max(slope, comm);
    largest             = Utilities::MPI::max(largest, comm);
    smallest            = Utilities::MPI::min(smallest, comm);
    deallog << name << ": largest |phi_a - phi_b| / distance over the faces "
            << std::setprecision(3) << slope
            << ", at most 1: " << yes_no(slope <= 1 + 1e-12) << std::endl;
    deallog << "  phi from " << smallest / h_min << " to " << largest / h_min
            << " finest edges, within -6 and 3: "
            << yes_no(smallest >= -6 * h_min * (1 + 1e-12) &&
                      largest <= cap * (1 + 1e-12))
            << "; largest phi the cap: "
            << yes_no(std::abs(largest - cap) <= 1e-12 * cap) << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check("uniform 0.02 m", small_dam_break, 0.02);
  check("adaptive 0.01-0.08 m",
        small_dam_break + R"(
subsection Grid
  subsection Adaptive refinement
    set Enabled       = true
    set Maximum level = 1
    set Minimum level = -2
  end
end
)",
        0.01);
}
