// Inflow faces (iMPM, 2D; doc/geometry.md, "Inflow"), checked against the
// mass balance and the volume balance of an incompressible fluid.
//
// 1. A channel 1.0 x 0.3 m of 0.02 m cells (2 x 2 points per cell, so the
//    sites are s = 0.01 m apart) fills through its Left face, of type
//    inflow with u = (U, 0) for y < H (U = 0.5 m/s, H = 0.1 m), and drains
//    through its open Right face. Checked in every statistics row:
//    - the points: n = n(0) + n_injected - n_removed, exactly;
//    - the mass: total_mass = n m (m = rho s^2), to round-off;
//    - the injection: every one of the H / s sites has let in floor(U t /
//      s) points, within one (the depth is a sum of U dt);
//    and at the end (t = 4 s): the outflow over the last second (n_removed, a
//    steady flow) against the inflow U H, within 3 %; Bernoulli: the steady,
//    frictionless flow keeps its energy head E = h + q^2 / (2 g h^2) (q =
//    U H) from the subcritical depth at the face (x = 0.05 m) to the
//    supercritical one downstream (x = 0.75 m), to the head lost by the
//    discretisation: 5 % measured at these 0.02 m cells (checked: below
//    6 %), 0.7 % at 0.01 m cells (checked: below 1.5 %), where the same
//    checks are repeated; no point left of the inflow face, every point in
//    the closed box of its cell.
// 2. A tank 0.5 m wide with 0.1 m of water at rest fills through its Left
//    face (U = 0.1 m/s, H = 0.05 m; the Right face a wall): the level
//    rises as 0.1 + U H t / 0.5, and the pressure 1 cm above the floor is
//    rho g (level - 0.01): at t = 2 s and x = 0.25 m the level within 2 mm
//    (a tenth of the rise; the inflow's jet makes waves) and the pressure
//    within 2 %.
// Run on 1 and 2 ranks with the same expected output.
#include <deal.II/base/mpi.h>

#include <impm/grid/background_grid.h>
#include <impm/particles/material_points.h>

#include <cmath>
#include <iomanip>

#include "tests.h"

namespace
{
  const std::string channel = R"(
set Dimension = 2
set Method    = iMPM
set End time  = 4
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 1.0, 0.3
  set Cell size    = 0.02
  subsection Boundary
    set Left   = inflow
    set Right  = open
    set Bottom = free slip
    set Top    = free slip
    subsection Inflow velocity
      set Function constants  = U=0.5, H=0.1
      set Function expression = y < H ? U : 0; 0
    end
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
    set Function expression = x < 0.1 && y < 0.1 ? 1 : 0
  end
  subsection Initial velocity
    set Function expression = 0.5; 0
  end
end
subsection Gravity
  set Vector = 0, -9.81
end
subsection Postprocess
  set Output interval        = 0.1
  set Output format          = none
  set List of postprocessors = fluid statistics, surface height, pressure probes
  subsection Surface height
    set Locations = 0.05; 0.75
  end
  subsection Pressure probes
    set Points = 0.25, 0.01
  end
end
)";

  const char *
  yes(const bool b)
  {
    return b ? "yes" : "NO";
  }

  void
  check_channel(const double cell_size, const double head_tolerance)
  {
    std::ostringstream progress;
    auto               sim = make_simulator<2>(
      with(channel,
           "Cell size    = 0.02",
           "Cell size    = " + std::to_string(cell_size)),
      "channel",
      progress);
    sim->run();
    const auto    &grid = sim->get_grid();
    const MPI_Comm comm = grid.communicator;

    const auto &columns = sim->get_statistics().columns();
    const auto &rows    = sim->get_statistics().rows();
    const auto  column  = [&](const std::string &name) {
      for (unsigned int i = 0; i < columns.size(); ++i)
        if (columns[i] == name)
          return i;
      AssertThrow(false, ExcMessage("no column " + name));
      return 0u;
    };
    const unsigned int t = column("time"), n = column("n_particles"),
                       in = column("n_injected"), out = column("n_removed"),
                       mass = column("total_mass");
    const double U = 0.5, H = 0.1, s = cell_size / 2, rho = 1000,
                 m = rho * s * s;
    const unsigned int sites = std::round(H / s);
    bool points_balance = true, mass_balance = true, injected_ok = true;
    for (const auto &row : rows)
      {
        points_balance =
          points_balance && row[n] == rows.front()[n] + row[in] - row[out];
        mass_balance =
          mass_balance && std::abs(row[mass] - m * row[n]) <= 1e-12 * row[mass];
        const double per_site = std::floor(U * row[t] / s + 1e-9);
        injected_ok = injected_ok && row[in] <= sites * per_site &&
                      row[in] >= sites * (per_site - 1);
      }
    deallog << "channel, " << std::setprecision(2) << cell_size
            << " m cells: n = n(0) + injected - removed in every row: "
            << yes(points_balance) << std::endl;
    deallog << "  total_mass = n rho s^2 in every row: " << yes(mass_balance)
            << std::endl;
    deallog << "  injected = " << sites
            << " sites x floor(U t / s) within one per site: "
            << yes(injected_ok) << std::endl;

    // The steady outflow over the last second.
    const auto  &last  = rows.back();
    unsigned int first = 0;
    while (rows[first][t] < last[t] - 1 - 1e-9)
      ++first;
    const double rate =
      (last[out] - rows[first][out]) * m / (last[t] - rows[first][t]);
    const double ratio = rate / (rho * U * H);
    deallog << "  outflow over [" << std::setprecision(3) << rows[first][t]
            << ", " << last[t] << "] s / inflow rho U H = "
            << std::setprecision(2) << ratio
            << ", within 3 %: " << yes(std::abs(ratio - 1) <= 0.03)
            << std::endl;

    const double q = U * H, g = 9.81;
    const auto   head = [&](const double h) { return h + q * q / (2 * g * h * h); };
    const double h_up = last[column("surface_height_0")],
                 h_down = last[column("surface_height_1")];
    const double head_ratio = head(h_down) / head(h_up);
    deallog << "  depth at the face " << std::setprecision(2) << h_up
            << " m (Froude " << q / h_up / std::sqrt(g * h_up)
            << "), downstream " << h_down << " m (Froude "
            << q / h_down / std::sqrt(g * h_down)
            << "); energy head downstream / at the face " << head_ratio
            << ", within " << 100 * head_tolerance
            << " %: " << yes(std::abs(head_ratio - 1) <= head_tolerance)
            << std::endl;

    unsigned int upstream = 0, outside_cell = 0;
    for (const auto &p : sim->get_points().handler)
      {
        const auto &cell = p.get_surrounding_cell();
        upstream += p.get_location()[0] < grid.lower_corner[0];
        for (unsigned int d = 0; d < 2; ++d)
          outside_cell += p.get_location()[d] < cell->vertex(0)[d] ||
                          p.get_location()[d] > cell->vertex(3)[d];
      }
    deallog << "  points left of the inflow face "
            << Utilities::MPI::sum(upstream, comm)
            << ", outside their cell's box "
            << Utilities::MPI::sum(outside_cell, comm) << std::endl;
  }

  void
  check_filling_tank()
  {
    std::string prm = with(channel, "Right  = open", "Right  = free slip");
    prm = with(prm, "Locations = 0.05; 0.75", "Locations = 0.25");
    prm = with(prm, "U=0.5, H=0.1", "U=0.1, H=0.05");
    prm = with(prm, "x < 0.1 && y < 0.1 ? 1 : 0", "y < 0.1 ? 1 : 0");
    prm = with(prm, "0.5; 0", "0; 0");
    prm = with(prm, "Upper corner = 1.0, 0.3", "Upper corner = 0.5, 0.3");
    prm = with(prm, "End time  = 4", "End time  = 2");
    std::ostringstream progress;
    auto sim = make_simulator<2>(prm, "filling_tank", progress);
    sim->run();
    const auto &columns = sim->get_statistics().columns();
    const auto &last    = sim->get_statistics().rows().back();
    double      level = 0, pressure = 0, time = 0;
    for (unsigned int i = 0; i < columns.size(); ++i)
      {
        if (columns[i] == "surface_height_0")
          level = last[i];
        if (columns[i] == "pressure_0")
          pressure = last[i];
        if (columns[i] == "time")
          time = last[i];
      }
    const double expected = 0.1 + 0.1 * 0.05 * time / 0.5;
    const double hydrostatic = 1000 * 9.81 * (expected - 0.01);
    deallog << "filling tank at t = " << time << " s: level "
            << std::setprecision(3) << level << " m against 0.1 + U H t / L = "
            << expected << " m, within 2 mm: "
            << yes(std::abs(level - expected) <= 0.002) << std::endl;
    deallog << "  pressure 1 cm above the floor / rho g (level - 0.01) = "
            << std::setprecision(2) << pressure / hydrostatic
            << ", within 2 %: "
            << yes(std::abs(pressure / hydrostatic - 1) <= 0.02) << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check_channel(0.02, 0.06);
  check_channel(0.01, 0.015);
  check_filling_tank();
}
