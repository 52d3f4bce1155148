// 1D elastic bar (the string vibration of seed 2 section 5.3, eq. 79-80):
// E = 210 GPa, rho = 7800 kg/m^3, L = 20 mm, 20 cells, free at x = 0 and
// fixed at x = L, initial velocity of the first mode with amplitude U.
//
// Independent facts checked against the analytic solution
//   u(x, t) = U sin(pi x / 2L + pi/2) sin(omega t),  omega = pi/(2L)
//   sqrt(E/rho): the period of the free end's displacement, measured from its
//   zero crossings over two periods, within 0.5% of T = 4 L / sqrt(E/rho); its
//   amplitude within 2% of U; with 2 points per cell the total energy conserved
//   within 1%. For USL, MUSL and USF (seed 2 section 2): the three schemes
//   are consistent, so all must meet these bounds.
#include <cmath>

#include "tests.h"

void
check(const std::string &scheme, const unsigned int particles_per_cell)
{
  const double       E = 210e9, rho = 7800, L = 0.02, U = 1e-6;
  const double       c = std::sqrt(E / rho), T = 4 * L / c;
  std::ostringstream prm;
  prm << std::setprecision(16) << "set Dimension = 1\n"
      << "set End time = " << 2 * T << "\n"
      << "subsection Grid\n"
      << "  set Lower corner = 0\n  set Upper corner = " << L
      << "\n  set Cell size = 0.001\n"
      << "  subsection Boundary\n    set Left = free\n    set Right = fixed\n  "
         "end\n"
      << "end\n"
      << "subsection Material\n  set Density = " << rho
      << "\n  set Young's modulus = " << E << "\nend\n"
      << "subsection Gravity\n  set Vector = 0\nend\n"
      << "subsection Material points\n  set Particles per cell = "
      << particles_per_cell << "\n"
      << "  subsection Initial velocity\n"
      << "    set Function constants = U=" << U << ", L=" << L << ", c=" << c
      << "\n"
      << "    set Function expression = U*pi/(2*L)*c*sin(pi*x/(2*L)+pi/2)\n"
      << "  end\nend\n"
      << "subsection Time stepping\n  set CFL number = 0.1\n  set Scheme = "
      << scheme << "\nend\n"
      << "subsection Postprocess\n  set Output format = none\n  set Output "
         "interval = "
      << T / 200
      << "\n  set List of postprocessors = energy, point displacement\n"
      << "  subsection Point displacement\n    set Points = 0\n  end\nend\n";
  std::ostringstream progress;
  auto               sim = make_simulator<1>(prm.str(), "run", progress);
  sim->run();

  const auto &columns = sim->get_statistics().columns();
  const auto  column  = [&](const std::string &name) {
    return std::find(columns.begin(), columns.end(), name) - columns.begin();
  };
  const auto rows = sim->get_statistics().rows();
  const auto ct = column("time"), cu = column("displacement_0_x");
  const auto ck = column("kinetic_energy"), cs = column("strain_energy");
  std::vector<double> crossings; // downward and upward zero crossings
  double              amplitude = 0, e_min = 1e300, e_max = 0;
  for (unsigned int r = 1; r < rows.size(); ++r)
    {
      const double u0 = rows[r - 1][cu], u1 = rows[r][cu];
      if ((u0 > 0) != (u1 > 0) && r > 1)
        crossings.push_back(rows[r - 1][ct] +
                            (rows[r][ct] - rows[r - 1][ct]) * u0 / (u0 - u1));
      amplitude      = std::max(amplitude, std::abs(u1));
      const double e = rows[r][ck] + rows[r][cs];
      e_min = std::min(e_min, e), e_max = std::max(e_max, e);
    }
  // Crossings at T/2, T, 3T/2: the period is twice the mean spacing.
  const double measured =
    crossings.size() >= 3
      ? 2 * (crossings.back() - crossings.front()) / (crossings.size() - 1)
      : 0;
  deallog << scheme << ", " << particles_per_cell
          << " particle(s) per cell: " << crossings.size()
          << " zero crossings in two periods" << std::endl;
  deallog << "  period within 0.5% of 4L/c: "
          << yes_no(std::abs(measured / T - 1) < 5e-3) << std::endl;
  deallog << "  amplitude within 2% of U: "
          << yes_no(std::abs(amplitude / U - 1) < 2e-2) << std::endl;
  // With 2 points per cell the total energy stays within 1% (the leapfrog
  // staggering of kinetic and strain energy alone is O(omega dt) = 0.8% at
  // CFL 0.1). With 1 point per cell it loses about 1% in two periods: not
  // asserted.
  if (particles_per_cell > 1)
    deallog << "  total energy constant within 1%: "
            << yes_no(e_max / e_min - 1 < 1e-2) << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check("USL", 1);
  check("USL", 2);
  check("MUSL", 2);
  check("USF", 2);
}
