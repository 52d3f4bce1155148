// The critical time step formulas of seed 2 section 4 against independent
// eigenvalue computations (LAPACK):
// - the two-cell coefficients of USL (eq. 41-46) and MUSL (eq. 58-61) equal
//   2 / sqrt(lambda_max) of the pair's own 3-node problem K phi = lambda M
//   phi (K of eq. 37, K_eq = N** N*^T K of eq. 57) for random layouts of 1-3
//   points per cell with one density, and for partly and more-than-partly
//   (fully) reconstructed nodal masses; the one-cell coefficient (eq. 75)
//   that of the single cell; all to 1e-12 relative;
// - hand values for one point at each cell centre: USL alpha = 1 with the
//   pair's own masses and sqrt(4/3) with fully reconstructed ones, and MUSL
//   alpha = 2 (partly reconstructed);
// - through the stability analysis mode: a uniform chain of N cells, one
//   point per cell at the centres, free-fixed ends, has
//   R_exact = 1 / cos(pi / (4N)) (the lowest-order closed form of the
//   fixed-free spring chain's highest mode), for N = 5 and 20, to 1e-10;
// - seed 2 section 5.1.1 Test 1 (free boundary, xi_b = 0, xi_r = -0.99):
//   R_exact = 0.88, R_one_cell = 0.14, R_two_cell = 0.91 as printed in the
//   paper (two digits, so to 0.01);
// - the same test with the first point at xi_r = -0.11 (issue 20 item 9):
//   the two-cell column is eq. 46's minimum over the pairs, here the pair at
//   the fixed end, evaluated by hand (the free-end pair's 1.05546 does not
//   bind); R_exact (the whole chain's) is printed beside it.
#include <deal.II/lac/lapack_full_matrix.h>

#include <impm/critical_time_step/critical_time_step_formulas.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <random>

#include "tests.h"

using namespace impm::CriticalTimeStepFormulas;

struct Point1D
{
  double       m, s;
  unsigned int cell; // 0 or 1
};

double
lambda_max(LAPACKFullMatrix<double> &A)
{
  A.compute_eigenvalues();
  double l = 0;
  for (unsigned int i = 0; i < A.m(); ++i)
    l = std::max(l, A.eigenvalue(i).real());
  return l;
}

// 2 / sqrt(lambda_max) of the pair with E = rho = A = h = 1, so that the
// original time step h / sqrt(E / rho) is 1 and this is alpha itself.
double
exact_pair(const std::vector<Point1D> &points,
           const PairNodalMasses      &masses,
           const bool                  musl)
{
  const double M[3] = {masses.left, masses.middle, masses.right};
  double       K1 = 0, K2 = 0; // eq. 38: E sum l_p / h^2 with l_p = m_p
  for (const auto &p : points)
    (p.cell == 0 ? K1 : K2) += p.m;
  FullMatrix<double> K(3, 3);
  K(0, 0) = K1, K(0, 1) = -K1, K(1, 0) = -K1;
  K(1, 1) = K1 + K2, K(1, 2) = -K2, K(2, 1) = -K2, K(2, 2) = K2;
  FullMatrix<double> A(3, 3);
  if (musl)
    {
      // K_eq = N** N*^T K: N**_Ip = m_p N_Ip, N*_Jp = N_Jp / M_J (eq. 55).
      FullMatrix<double> R(3, 3); // N** N*^T
      for (const auto &p : points)
        {
          double N[3]   = {0, 0, 0};
          N[p.cell]     = 1 - p.s;
          N[p.cell + 1] = p.s;
          for (unsigned int I = 0; I < 3; ++I)
            for (unsigned int J = 0; J < 3; ++J)
              R(I, J) += p.m * N[I] * N[J] / M[J];
        }
      R.mmult(A, K);
    }
  else
    A = K;
  LAPACKFullMatrix<double> B(3, 3); // M^-1 A
  for (unsigned int I = 0; I < 3; ++I)
    for (unsigned int J = 0; J < 3; ++J)
      B(I, J) = A(I, J) / M[I];
  return 2 / std::sqrt(lambda_max(B));
}

void
check_pairs()
{
  std::mt19937 random(2020);
  const auto   uniform = [&](const double a, const double b) {
    return a + (b - a) * (random() / 4294967296.);
  };
  double       worst_usl = 0, worst_musl = 0, worst_one = 0;
  unsigned int n_cases = 0;
  for (unsigned int trial = 0; trial < 200; ++trial)
    {
      std::vector<Point1D> points;
      CellMoments          cells[2];
      for (unsigned int c = 0; c < 2; ++c)
        for (unsigned int k = 1 + random() % 3; k > 0; --k)
          {
            const Point1D p{uniform(0.5, 1.5), uniform(0.001, 0.999), c};
            points.push_back(p);
            cells[c].add(p.m, p.s, 1.);
          }
      PairNodalMasses masses = partly_reconstructed(cells[0], cells[1]);
      for (const bool full : {false, true})
        {
          if (full) // neighbours outside the pair add to the end nodes
            masses.left += uniform(0, 1), masses.right += uniform(0, 1);
          const double usl  = alpha_two_cell_usl(cells[0], cells[1], masses);
          const double musl = alpha_two_cell_musl(cells[0], cells[1], masses);
          worst_usl =
            std::max(worst_usl,
                     std::abs(usl / exact_pair(points, masses, false) - 1));
          worst_musl =
            std::max(worst_musl,
                     std::abs(musl / exact_pair(points, masses, true) - 1));
          ++n_cases;
        }
      // One cell: the 2 x 2 problem K1 [1 -1; -1 1], diag(M_{I-1}, M_I).
      const double exact_one =
        2 /
        std::sqrt(cells[0].mass * (1 / cells[0].lower + 1 / cells[0].upper));
      worst_one =
        std::max(worst_one,
                 std::abs(
                   alpha_one_cell(cells[0], cells[0].lower, cells[0].upper) /
                     exact_one -
                   1));
    }
  deallog << n_cases << " random pairs: USL eq. 46 = exact to 1e-12: "
          << yes_no(worst_usl < 1e-12) << std::endl;
  deallog << n_cases << " random pairs: MUSL eq. 60-61 = exact to 1e-12: "
          << yes_no(worst_musl < 1e-12) << std::endl;
  deallog << "one cell eq. 75 = exact to 1e-12: " << yes_no(worst_one < 1e-12)
          << std::endl;

  // Hand values: one point of mass 1 at each cell centre.
  CellMoments centre;
  centre.add(1, 0.5, 1);
  const PairNodalMasses own = partly_reconstructed(centre, centre);
  deallog << "centred, own masses: USL alpha = 1: "
          << yes_no(std::abs(alpha_two_cell_usl(centre, centre, own) - 1) <
                    1e-14)
          << ", MUSL alpha = 2: "
          << yes_no(std::abs(alpha_two_cell_musl(centre, centre, own) - 2) <
                    1e-14)
          << std::endl;
  deallog << "centred, full masses: USL alpha = sqrt(4/3): "
          << yes_no(std::abs(alpha_two_cell_usl(centre, centre, {1, 1, 1}) -
                             std::sqrt(4. / 3)) < 1e-14)
          << std::endl;
}

// One row of stability.csv of a 1D sweep run through the Simulator.
std::vector<double>
stability_row(const unsigned int n_cells,
              const std::string &coordinates,
              const unsigned int swept,
              const double       xi)
{
  std::ostringstream prm;
  prm << "set Dimension = 1\nset Mode = stability analysis\n"
      << "subsection Grid\n  set Lower corner = 0\n  set Upper corner = "
      << n_cells << "\n  set Cell size = 1\n"
      << "  subsection Boundary\n    set Left = free\n    set Right = fixed\n"
      << "  end\nend\n"
      << "subsection Material\n  set Density = 1\n  set Young's modulus = "
         "10000\nend\n"
      << "subsection Stability analysis\n  set Scheme = USL\n"
      << "  set Particle parent coordinates = " << coordinates << "\n"
      << "  set Swept particle = " << swept << "\n  set Sweep from = " << xi
      << "\n  set Sweep to = " << xi << "\n  set Sweep points = 1\n"
      << "  set Nodal masses = full\nend\n";
  std::ostringstream progress;
  make_simulator<1>(prm.str(), "run", progress)->run();
  std::ifstream in("run/stability.csv");
  std::string   line;
  std::getline(in, line);
  std::getline(in, line);
  return Utilities::string_to_double(Utilities::split_string_list(line));
}

std::string
centres(const unsigned int n)
{
  std::string s = "0";
  for (unsigned int i = 1; i < n; ++i)
    s += ",0";
  return s;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check_pairs();

  for (const unsigned int n : {5u, 20u})
    {
      const auto row = stability_row(n, centres(n), 0, 0.);
      deallog << n << " centred cells, free-fixed: R_exact = 1/cos(pi/4N) "
              << "to 1e-10: "
              << yes_no(std::abs(row[1] * std::cos(M_PI / (4 * n)) - 1) < 1e-10)
              << std::endl;
    }

  // Test 1 of seed 2 section 5.1: blue point in the free-end cell at its
  // centre, red point next to it at xi_r = -0.99.
  const auto row = stability_row(20, centres(20), 1, -0.99);
  deallog << "Test 1, xi_r = -0.99: R_exact = 0.88: "
          << yes_no(std::abs(row[1] - 0.88) < 0.01)
          << ", R_one_cell = 0.14: " << yes_no(std::abs(row[3] - 0.14) < 0.01)
          << ", R_two_cell = 0.91: " << yes_no(std::abs(row[4] - 0.91) < 0.01)
          << std::endl;

  // Issue 20 item 9: the first point swept to xi_r = -0.11 (fully
  // reconstructed masses). The two-cell column is the smallest eq. 46 over
  // all pairs of neighbouring cells, evaluated here by hand (m = 1 per
  // cell): the free-end pair (cells 0, 1; M = 0.555, 0.945, 1) gives
  // 1.05546, the interior pairs (M = 1, 1, 1) sqrt(4/3), and the pair at
  // the fixed end (cells 18, 19; M = 1, 1, 0.5, the fixed node's mass from
  // cell 19 alone) 1.05146, which binds. Eq. 41-46 treat the pair's three
  // nodes as free; with the fixed node's row and column removed the pair's
  // exact coefficient is 2 / sqrt(lambda_max) of the 2 x 2 problem, 1.2361:
  // by eigenvalue interlacing a fixed node only lowers lambda_max, so eq. 46
  // there is conservative (by 18 %). Pairs do not bound the chain: R_exact
  // (1.0002, printed) is below every pair's coefficient, as a uniform
  // chain's 1 is below an interior pair's sqrt(4/3); hence the CFL number
  // below 1 that the two-cell formula needs (doc/critical_time_step.md).
  {
    const auto eq46 = [](const double M0, const double M1, const double M2) {
      const double C1 = 1 / M0 + 1 / M1, C2 = 1 / M1 + 1 / M2;
      return std::sqrt(
        8 / (C1 + C2 + std::sqrt((C1 - C2) * (C1 - C2) + 4 / (M1 * M1))));
    };
    const double xi       = -0.11;
    const double free_end = eq46((1 - xi) / 2, (1 + xi) / 2 + 0.5, 1);
    const double interior = eq46(1, 1, 1);
    const double fixed    = eq46(1, 1, 0.5);
    // Nodes 18 and 19 with 20 fixed: K = [1 -1; -1 2], M = diag(1, 1).
    const double lambda_fixed = 1.5 + std::sqrt(0.25 + 1);
    const auto   swept        = stability_row(20, centres(20), 0, xi);
    deallog << "Test 1, first point at xi_r = -0.11: eq. 46 free-end pair "
            << std::setprecision(6) << free_end << ", interior "
            << interior << ", fixed-end pair " << fixed
            << " (with the fixed node removed " << 2 / std::sqrt(lambda_fixed)
            << "); R_two_cell = the fixed-end pair's to 1e-10: "
            << yes_no(std::abs(swept[4] - fixed) < 1e-10 &&
                      fixed < std::min(free_end, interior))
            << "; R_exact " << swept[1] << ", R_one_cell " << swept[3]
            << std::endl;
  }
}
