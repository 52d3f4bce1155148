// The pressure of the increment (iMPM, doc/incompressible_mpm.md, "The
// pressure of the increment"): the pressure a step reports does not depend
// on the step's size: the part of the projection that removes the
// divergence v^n brought from the last step is divided by the last step's
// dt, over which it arose, not by this one's. The small dam break of tests.h (a 0.6 x 0.4 m
// column in a 1.6 x 0.8 m tank of 0.02 m cells, rho = 1000, g = 9.8):
// 1. At t = 0, before any step: the cell pressure against the exact initial
//    pressure of a dam break, laplacian p = 0 in the column with p = 0 on
//    its top and its free side x = a, dp/dx = 0 on the wall x = 0 and
//    dp/dy = -rho g on the floor:
//      p = rho g (H - y) - (2 rho g / H) sum_n cosh(k x) cos(k y)
//                                              / (k^2 cosh(k a)),
//    k = (2 n + 1) pi / (2 H). Checked: the L2 error over the fluid cells
//    within 1 % of the L2 norm of p, the floor cell at the wall within 1 %
//    of rho g H.
// 2. The run to T = 100 / 512 s with Fixed time step dt = 1/512 s, then one
//    more step from the state at T: of dt, or of dt / 100 (End time =
//    T + dt / 100). The two pressures, in every fluid cell of both, within
//    2 % of rho g H (measured: the same to round-off, 1e-12 rho g H: the
//    reported pressure divides the divergence v^n brought from the last
//    step by the last step's dt); the potential of the kept divergence
//    after the short step is printed in units of rho g H (what the
//    projection of v* alone would have added to the pressure: several
//    times rho g H).
// Run on 1 and 2 ranks with the same expected output.
#include <deal.II/base/mpi.h>

#include <impm/core/simulator.h>
#include <impm/free_surface/level_set.h>
#include <impm/methods/impm/incompressible.h>

#include <map>

#include <cmath>
#include <iomanip>

#include "tests.h"

namespace
{
  constexpr double rho = 1000, g = 9.8, H = 0.4, a = 0.6;
  constexpr double dt  = 1. / 512, T = 100. / 512;

  std::string
  scene(const double end_time)
  {
    std::ostringstream end;
    end << std::setprecision(17) << end_time;
    return small_dam_break + "set End time = " + end.str() + R"(
subsection Time stepping
  set Fixed time step = 0.001953125
end
subsection Postprocess
  set Output format          = none
  set List of postprocessors =
end
)";
  }

  double
  exact_initial_pressure(const double x, const double y)
  {
    double sum = 0;
    for (unsigned int n = 0; n < 400; ++n)
      {
        const double k = (2 * n + 1) * M_PI / (2 * H);
        // cosh(k x) / cosh(k a) without overflow.
        const double ratio = std::exp(k * (x - a)) * (1 + std::exp(-2 * k * x)) /
                             (1 + std::exp(-2 * k * a));
        sum += ratio * std::cos(k * y) / (k * k);
      }
    return rho * g * (H - y) - 2 * rho * g / H * sum;
  }

  /// The fluid cells' pressure, owned cells, by cell id (the same grid in
  /// both runs).
  std::map<CellId, double>
  fluid_pressure(impm::Simulator<2> &sim, const bool kept = false)
  {
    impm::SimulationState<2> state{sim.get_grid(), sim.get_points(), 0.};
    sim.get_method().fill_state(state);
    auto &table = sim.get_cells();
    // The projection's pressure minus the reported one: the part divided
    // by this step's dt, (1 - dt / dt_last) q.
    const auto &projection =
      dynamic_cast<impm::Methods::Incompressible<2> &>(sim.get_method())
        .get_incompressible_mpm()
        .pressure_problem.pressure;
    std::map<CellId, double> p;
    for (const unsigned int c : table.owned_cells)
      if (state.level_set->type[c] == impm::CellType::fluid)
        p[table.cells[c]->id()] = kept ? projection[c] - (*state.pressure)[c] :
                                         (*state.pressure)[c];
    return p;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  const MPI_Comm comm = MPI_COMM_WORLD;

  {
    std::ostringstream progress;
    auto               sim = make_simulator<2>(scene(T), "initial", progress);
    sim->setup();
    impm::SimulationState<2> state{sim->get_grid(), sim->get_points(), 0.};
    sim->get_method().fill_state(state);
    const auto &table = sim->get_cells();
    double      error2 = 0, norm2 = 0, corner = 0;
    for (const unsigned int c : table.owned_cells)
      if (state.level_set->type[c] == impm::CellType::fluid)
        {
          const Point<2> &x     = table.centres[c];
          const double    exact = exact_initial_pressure(x[0], x[1]);
          const double    p     = (*state.pressure)[c];
          error2 += (p - exact) * (p - exact);
          norm2 += exact * exact;
          if (x[0] < 0.02 && x[1] < 0.02)
            corner = p - exact;
        }
    error2          = Utilities::MPI::sum(error2, comm);
    norm2           = Utilities::MPI::sum(norm2, comm);
    corner          = Utilities::MPI::sum(corner, comm);
    const double L2 = std::sqrt(error2 / norm2);
    deallog << "t = 0: L2 error against the exact initial pressure "
            << std::setprecision(2) << 100 * L2
            << " %, within 1 %: " << (L2 <= 0.01 ? "yes" : "NO") << std::endl;
    deallog << "  the floor cell at the wall (exact 0.82 rho g H) off by "
            << 100 * std::abs(corner) / (rho * g * H)
            << " % of rho g H, within 1 %: "
            << (std::abs(corner) <= 0.01 * rho * g * H ? "yes" : "NO")
            << std::endl;
  }

  std::ostringstream progress;
  auto normal = make_simulator<2>(scene(T + dt), "normal", progress);
  normal->run();
  auto short_step = make_simulator<2>(scene(T + dt / 100), "short", progress);
  short_step->run();
  const auto p_normal = fluid_pressure(*normal);
  const auto p_short  = fluid_pressure(*short_step);
  const auto kept     = fluid_pressure(*short_step, /*kept=*/true);
  double     largest = 0, largest_kept = 0;
  unsigned int compared = 0;
  for (const auto &[id, p] : p_short)
    if (const auto other = p_normal.find(id); other != p_normal.end())
      {
        largest = std::max(largest, std::abs(p - other->second));
        ++compared;
      }
  for (const auto &[id, r] : kept)
    largest_kept = std::max(largest_kept, std::abs(r));
  largest      = Utilities::MPI::max(largest, comm);
  largest_kept = Utilities::MPI::max(largest_kept, comm);
  compared     = Utilities::MPI::sum(compared, comm);
  const double rgh = rho * g * H;
  deallog << "from t = " << std::setprecision(4) << T
          << " s, a step of dt / 100 against one of dt, over " << compared
          << " fluid cells: largest difference "
          << (largest <= 1e-9 * rgh ? "below 1e-9 rho g H (round-off)" :
                                      "above 1e-9 rho g H")
          << ", within 2 % of rho g H: " << (largest <= 0.02 * rgh ? "yes" : "NO")
          << std::endl;
  deallog << "  the kept divergence's potential after the short step is "
          << (largest_kept > rgh ? "above" : "below")
          << " rho g H (largest " << std::setprecision(1)
          << largest_kept / rgh << " rho g H)" << std::endl;
}
