// Free fall of an elastic block that touches no wall (2D and 3D).
//
// Independent facts checked against the analytic solution:
//   total momentum        p(t) = -M g t          to round-off (1e-12),
//   centre of mass        y(t) = y0 - g t^2/2 - g t dt/2,
// the last term being the exact O(dt) offset of the leapfrog/symplectic
// position update with a constant step (y_n = y0 - g dt^2 n(n+1)/2).
#include <impm/particles/particle_properties.h>

#include "tests.h"

template <int dim>
void
check()
{
  using Props           = impm::ParticleProperties<dim>;
  const double       g  = 9.81;
  const double       dt = 2e-4;
  std::ostringstream prm;
  prm
    << "set Dimension = " << dim << "\n"
    << "set End time = 0.1\n"
    << "subsection Grid\n"
    << "  set Lower corner = " << (dim == 2 ? "0,0" : "0,0,0") << "\n"
    << "  set Upper corner = " << (dim == 2 ? "1,1" : "1,1,1") << "\n"
    << "  set Cell size = " << (dim == 2 ? 0.05 : 0.1) << "\n"
    << "end\n"
    << "subsection Material\n"
    << "  set Young's modulus = 1e6\n"
    << "  set Poisson's ratio = 0.3\n"
    << "end\n"
    << "subsection Material points\n"
    << "  subsection Region\n"
    << "    set Function expression = (x > 0.3 && x < 0.7 && y > 0.6 && y < 0.9"
    << (dim == 3 ? " && z > 0.3 && z < 0.7" : "") << ") ? 1 : 0\n"
    << "  end\n"
    << "end\n"
    << "subsection Time stepping\n"
    << "  set Fixed time step = " << dt << "\n"
    << "end\n"
    << "subsection Postprocess\n"
    << "  set Output format = none\n"
    << "  set Output interval = 0.1\n"
    << "end\n";
  std::ostringstream progress;
  auto               sim = make_simulator<dim>(prm.str(), "run", progress);
  sim->setup();

  auto centre_of_mass = [&]() {
    double         M = 0;
    Tensor<1, dim> moment, momentum;
    for (const auto &particle : sim->get_points().handler)
      {
        const auto props = particle.get_properties();
        M += props[Props::mass];
        for (unsigned int d = 0; d < dim; ++d)
          {
            moment[d] += props[Props::mass] * particle.get_location()[d];
            momentum[d] += props[Props::mass] * props[Props::velocity + d];
          }
      }
    M = Utilities::MPI::sum(M, MPI_COMM_WORLD);
    return std::make_tuple(
      M,
      Tensor<1, dim>(Utilities::MPI::sum(moment, MPI_COMM_WORLD) / M),
      Tensor<1, dim>(Utilities::MPI::sum(momentum, MPI_COMM_WORLD)));
  };
  const auto [M, y0, p0] = centre_of_mass();
  sim->run();
  const auto [M1, y1, p1] = centre_of_mass();
  const double t          = sim->get_time_control().time;

  Tensor<1, dim> expected_momentum;
  expected_momentum[1]           = -M * g * t;
  Tensor<1, dim> expected_centre = y0;
  expected_centre[1] -= g * t * t / 2 + g * t * dt / 2;

  deallog << dim << "D: " << sim->get_time_control().step
          << " steps to t = " << t << std::endl;
  deallog << "  mass unchanged: " << yes_no(std::abs(M1 - M) < 1e-14 * M)
          << std::endl;
  deallog << "  momentum = -M g t to 1e-12: "
          << yes_no((p1 - expected_momentum).norm() < 1e-12 * M * g * t)
          << std::endl;
  deallog << "  centre of mass = y0 - g t^2/2 - g t dt/2 to 1e-10 m: "
          << yes_no((y1 - expected_centre).norm() < 1e-10) << std::endl;
  deallog << "  O(dt) offset from y0 - g t^2/2, relative to g t dt/2: "
          << (y0[1] - g * t * t / 2 - y1[1]) / (g * t * dt / 2) << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
