// Exact conservation of mass and momentum by P2G and G2P (seed 2 eq. 6-8;
// seed 1 eq. 16-17), on a uniform grid and on a grid with hanging nodes, in 2D
// and 3D.
//
// Independent facts checked (partition of unity of the Q1 shape functions,
// preserved by the hanging-node condensation):
//   sum_I m_I          = sum_p m_p
//   sum_I m_I v_I      = sum_p m_p v_p
//   sum_I f_int,I      = 0 for any particle stresses
//   after one step with free boundaries:
//   sum_p m_p v_p(new) - sum_p m_p v_p(old) = dt M g
// Particles carry random velocities and stresses; all to round-off.
#include <impm/particles/particle_properties.h>

#include <limits>
#include <random>

#include "tests.h"

template <int dim>
void
check(const unsigned int refinement_levels)
{
  using Props = impm::ParticleProperties<dim>;
  std::ostringstream prm;
  prm << "set Dimension = " << dim << "\n"
      << "subsection Grid\n"
      << "  set Lower corner = " << (dim == 2 ? "0,0" : "0,0,0") << "\n"
      << "  set Upper corner = " << (dim == 2 ? "1,1" : "1,1,1") << "\n"
      << "  set Cell size = 0.25\n"
      << "  subsection Boundary\n";
  for (const char *face : {"Left", "Right", "Bottom", "Top", "Front", "Back"})
    if (dim == 3 ||
        (std::string(face) != "Front" && std::string(face) != "Back"))
      prm << "    set " << face << " = free\n";
  prm << "  end\n"
      << "  subsection Static refinement\n"
      << "    set Levels = " << refinement_levels << "\n"
      << "    subsection Region\n"
      << "      set Function expression = x < 0.5 ? 1 : 0\n"
      << "    end\n"
      << "  end\n"
      << "end\n"
      << "subsection Material points\n"
      << "  set Particles per cell = 3\n"
      << "end\n"
      << "subsection Gravity\n"
      << "  set Vector = " << (dim == 2 ? "0.3,-9.81" : "0.3,-9.81,1.7") << "\n"
      << "end\n"
      << "subsection Postprocess\n"
      << "  set Output format = none\n"
      << "end\n";
  std::ostringstream progress;
  auto               sim = make_simulator<dim>(prm.str(), "run", progress);
  sim->setup();

  std::mt19937                           rng(42);
  std::uniform_real_distribution<double> uniform(-1, 1);
  double                                 particle_mass = 0;
  Tensor<1, dim>                         particle_momentum;
  for (auto &particle : sim->get_points().handler)
    {
      auto props = particle.get_properties();
      for (unsigned int d = 0; d < dim; ++d)
        props[Props::velocity + d] = uniform(rng);
      for (unsigned int i = 0; i < Props::n_tensor_components; ++i)
        props[Props::stress + i] = 1e3 * uniform(rng);
      particle_mass += props[Props::mass];
      for (unsigned int d = 0; d < dim; ++d)
        particle_momentum[d] += props[Props::mass] * props[Props::velocity + d];
    }
  particle_mass     = Utilities::MPI::sum(particle_mass, MPI_COMM_WORLD);
  particle_momentum = Utilities::MPI::sum(particle_momentum, MPI_COMM_WORLD);

  auto &mpm = sim->get_method().transfer();
  mpm.update_active_region();
  mpm.particle_to_grid();
  // Sums over nodes: component 0 of the mass vector holds m_I once per node.
  double         nodal_mass = 0;
  Tensor<1, dim> nodal_momentum, nodal_force;
  // The vector component of each dof, from the FE.
  std::vector<unsigned char> component(sim->get_grid().dof_handler.n_dofs(), 0);
  {
    std::vector<types::global_dof_index> indices(
      sim->get_grid().fe.n_dofs_per_cell());
    for (const auto &cell : sim->get_grid().dof_handler.active_cell_iterators())
      if (!cell->is_artificial())
        {
          cell->get_dof_indices(indices);
          for (unsigned int k = 0; k < indices.size(); ++k)
            component[indices[k]] =
              sim->get_grid().fe.system_to_component_index(k).first;
        }
  }
  Tensor<1, dim> total_force;
  double         force_scale = 0; // sum of |nodal force| components
  for (const auto i : sim->get_grid().locally_owned_dofs)
    {
      const unsigned int c = component[i];
      if (c == 0)
        nodal_mass += mpm.mass(i);
      nodal_momentum[c] += mpm.momentum(i);
      total_force[c] += mpm.force(i);
      force_scale += std::abs(mpm.force(i));
    }
  nodal_mass     = Utilities::MPI::sum(nodal_mass, MPI_COMM_WORLD);
  nodal_momentum = Utilities::MPI::sum(nodal_momentum, MPI_COMM_WORLD);
  total_force    = Utilities::MPI::sum(total_force, MPI_COMM_WORLD);
  force_scale    = Utilities::MPI::sum(force_scale, MPI_COMM_WORLD);
  // The internal forces cancel: total force = M g.
  const Tensor<1, dim> internal_force =
    total_force - particle_mass * sim->get_gravity();

  const double dt = 1e-3;
  mpm.update_grid(dt, 0);
  mpm.grid_to_particles(dt);
  Tensor<1, dim> new_momentum;
  for (const auto &particle : sim->get_points().handler)
    {
      const auto props = particle.get_properties();
      for (unsigned int d = 0; d < dim; ++d)
        new_momentum[d] += props[Props::mass] * props[Props::velocity + d];
    }
  new_momentum = Utilities::MPI::sum(new_momentum, MPI_COMM_WORLD);
  const Tensor<1, dim> momentum_change_error =
    new_momentum - particle_momentum - dt * particle_mass * sim->get_gravity();

  // Round-off bound of sums over N particle contributions: N machine epsilons.
  const double n_particles = sim->get_points().handler.n_global_particles();
  const double round_off = n_particles * std::numeric_limits<double>::epsilon();
  const double momentum_scale = particle_mass * 1.0; // |v_p| <= 1
  deallog << dim << "D, static refinement levels " << refinement_levels << ": "
          << sim->get_points().handler.n_global_particles() << " particles, "
          << sim->get_grid().get_triangulation().n_global_active_cells()
          << " cells, grid has hanging nodes: "
          << yes_no(Utilities::MPI::sum(
                      sim->get_grid().hanging_node_constraints.n_constraints(),
                      MPI_COMM_WORLD) > 0)
          << std::endl;
  deallog << "  nodal mass = particle mass to round-off: "
          << yes_no(std::abs(nodal_mass - particle_mass) <
                    round_off * particle_mass)
          << std::endl;
  deallog << "  nodal momentum = particle momentum to round-off: "
          << yes_no((nodal_momentum - particle_momentum).norm() <
                    round_off * momentum_scale)
          << std::endl;
  deallog << "  internal forces sum to zero to round-off: "
          << yes_no(internal_force.norm() < round_off * force_scale)
          << std::endl;
  deallog << "  G2P momentum change = dt M g to round-off: "
          << yes_no(momentum_change_error.norm() < round_off * momentum_scale)
          << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>(0);
  check<2>(2);
  check<3>(0);
  check<3>(1);
}
