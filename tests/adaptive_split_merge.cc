// The points across a refinement and a coarsening of the grid
// (AdaptiveRefinement::split_and_merge), in 2D and 3D: a block of solid
// (explicit MPM, 2 x 2 (x 2) points per cell) with a rotating velocity
// field and random stresses; every cell holding points is refined, then
// every family coarsened again.
//
// Independent facts checked:
//   - splitting keeps mass, momentum and the first moment of mass exactly
//     (children of m / 2^dim with the parent's velocity, placed
//     symmetrically), merging to round-off (sums);
//   - the mass-weighted stress is kept (merging averages it by mass);
//   - the kinetic energy does not grow (merging a slot keeps its momentum:
//     sum m v^2 / 2 >= (sum m v)^2 / (2 sum m));
//   - after each adaptation every cell of the block's interior holds the
//     target 2^dim points, and the ids are unique.
#include <impm/particles/particle_properties.h>

#include <random>
#include <set>

#include "tests.h"

template <int dim>
struct Sums
{
  double         mass = 0, kinetic = 0, stress = 0;
  Tensor<1, dim> momentum, moment;
};

template <int dim>
Sums<dim>
sums(const impm::MaterialPoints<dim> &points)
{
  using Props = impm::ParticleProperties<dim>;
  Sums<dim> s;
  for (const auto &p : points.handler)
    {
      const auto   q = p.get_properties();
      const double m = q[Props::mass];
      s.mass += m;
      s.stress += m * q[Props::stress];
      for (unsigned int d = 0; d < dim; ++d)
        {
          s.momentum[d] += m * q[Props::velocity + d];
          s.moment[d] += m * p.get_location()[d];
          s.kinetic +=
            0.5 * m * q[Props::velocity + d] * q[Props::velocity + d];
        }
    }
  s.mass     = Utilities::MPI::sum(s.mass, MPI_COMM_WORLD);
  s.kinetic  = Utilities::MPI::sum(s.kinetic, MPI_COMM_WORLD);
  s.stress   = Utilities::MPI::sum(s.stress, MPI_COMM_WORLD);
  s.momentum = Utilities::MPI::sum(s.momentum, MPI_COMM_WORLD);
  s.moment   = Utilities::MPI::sum(s.moment, MPI_COMM_WORLD);
  return s;
}

template <int dim>
void
compare(const std::string &what,
        const Sums<dim>   &before,
        const Sums<dim>   &after,
        const double       tolerance)
{
  const double dm = std::abs(after.mass - before.mass) / before.mass;
  const double dp =
    (after.momentum - before.momentum).norm() / before.momentum.norm();
  const double dx =
    (after.moment - before.moment).norm() / before.moment.norm();
  const double ds =
    std::abs(after.stress - before.stress) / std::abs(before.stress);
  deallog << what << ": mass " << yes_no(dm <= tolerance) << ", momentum "
          << yes_no(dp <= tolerance) << ", first moment "
          << yes_no(dx <= tolerance) << ", mass-weighted stress "
          << yes_no(ds <= 1e-12) << ", kinetic energy not grown "
          << yes_no(after.kinetic <= before.kinetic * (1 + tolerance))
          << std::endl;
}

/// The modules the test drives by hand, set up from a parameter file as
/// Simulator::setup() does for an explicit run on the coarse grid.
template <int dim>
struct Scene
{
  explicit Scene(const std::string &text)
      : grid(MPI_COMM_WORLD)
  {
    ParameterHandler prm;
    impm::Simulator<dim>::declare_parameters(prm);
    prm.parse_input_from_string(text);
    grid.parse_parameters(prm);
    adaptive.parse_parameters(prm);
    grid.build_obstacle(0);
    points.parse_parameters(prm, ".");
    prm.enter_subsection("Material");
    const double density = prm.get_double("Density");
    prm.leave_subsection();
    grid.create_triangulation();
    grid.setup_dofs();
    points.seed(grid, {density});
    adaptive.initialize(grid, points);
  }

  const impm::BackgroundGrid<dim> &
  get_grid() const
  {
    return grid;
  }
  const impm::MaterialPoints<dim> &
  get_points() const
  {
    return points;
  }

  impm::BackgroundGrid<dim>     grid;
  impm::MaterialPoints<dim>     points;
  impm::CellTable<dim>          cells;
  impm::AdaptiveRefinement<dim> adaptive;
};

template <int dim>
void
check_counts(const std::string &what, const Scene<dim> &sim)
{
  // Cells whose closure lies inside the block 0.2 < x, y, z < 0.6.
  unsigned int n_interior = 0, n_wrong = 0;
  for (const auto &cell :
       sim.get_grid().get_triangulation().active_cell_iterators())
    if (cell->is_locally_owned())
      {
        bool inside = true;
        for (unsigned int v = 0; v < cell->n_vertices(); ++v)
          for (unsigned int d = 0; d < dim; ++d)
            inside = inside && cell->vertex(v)[d] > 0.2 - 1e-12 &&
                     cell->vertex(v)[d] < 0.6 + 1e-12;
        if (!inside)
          continue;
        ++n_interior;
        if (sim.get_points().handler.n_particles_in_cell(cell) != (1u << dim))
          ++n_wrong;
      }
  std::set<types::particle_index> ids;
  for (const auto &p : sim.get_points().handler)
    ids.insert(p.get_id());
  const unsigned long long n_ids =
    Utilities::MPI::sum<unsigned long long>(ids.size(), MPI_COMM_WORLD);
  // Unique across ranks: the distinct ids of all ranks, counted on rank 0.
  std::vector<std::vector<types::particle_index>> all =
    Utilities::MPI::gather(MPI_COMM_WORLD,
                           std::vector<types::particle_index>(ids.begin(),
                                                              ids.end()));
  std::set<types::particle_index> global;
  for (const auto &v : all)
    global.insert(v.begin(), v.end());
  const bool unique = Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0 ||
                      global.size() == n_ids;
  deallog << what << ": interior cells "
          << Utilities::MPI::sum(n_interior, MPI_COMM_WORLD)
          << ", of them holding other than " << (1u << dim) << " points "
          << Utilities::MPI::sum(n_wrong, MPI_COMM_WORLD) << "; ids unique "
          << yes_no(unique) << std::endl;
}

template <int dim>
void
check()
{
  using Props = impm::ParticleProperties<dim>;
  deallog << "dim " << dim << std::endl;
  std::ostringstream prm;
  prm << "set Dimension = " << dim << "\n"
      << "subsection Grid\n"
      << "  set Lower corner = " << (dim == 2 ? "0,0" : "0,0,0") << "\n"
      << "  set Upper corner = " << (dim == 2 ? "0.8,0.8" : "0.8,0.8,0.8")
      << "\n"
      << "  set Cell size = 0.2\n"
      << "  subsection Adaptive refinement\n"
      << "    set Enabled = true\n"
      << "    set Criterion = material\n"
      << "    set Maximum level = 1\n"
      << "  end\n"
      << "end\n"
      << "subsection Material points\n"
      << "  set Particles per cell = 2\n"
      << "  subsection Region\n"
      << "    set Function expression = "
      << (dim == 2 ? "x > 0.2 && x < 0.6 && y > 0.2 && y < 0.6"
                   : "x > 0.2 && x < 0.6 && y > 0.2 && y < 0.6 && z > 0.2 && "
                     "z < 0.6")
      << " ? 1 : 0\n"
      << "  end\n"
      << "  subsection Initial velocity\n"
      << "    set Function expression = "
      << (dim == 2 ? "0.5 - y; x - 0.3" : "0.5 - y; x - 0.3; 0.1") << "\n"
      << "  end\n"
      << "end\n"
      << "subsection Postprocess\n"
      << "  set Output format = none\n"
      << "end\n";
  // Seeded on the coarse grid only: the adaptation is driven by hand below.
  auto sim = std::make_unique<Scene<dim>>(prm.str());

  std::mt19937                           rng(7);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (auto &p : sim->points.handler)
    for (unsigned int i = 0; i < Props::n_tensor_components; ++i)
      p.get_properties()[Props::stress + i] = 1e3 * uniform(rng);
  check_counts("coarse", *sim);

  const Sums<dim> start = sums(sim->points);
  for (const auto &cell : sim->grid.get_triangulation().active_cell_iterators())
    if (cell->is_locally_owned() &&
        sim->points.handler.n_particles_in_cell(cell) > 0)
      cell->set_refine_flag();
  sim->adaptive.execute(sim->grid, sim->cells, sim->points);
  const auto split =
    sim->adaptive.split_and_merge(sim->grid, sim->cells, sim->points, 0.);
  const Sums<dim> refined = sums(sim->points);
  deallog << "refined: points split "
          << Utilities::MPI::sum(split.first, MPI_COMM_WORLD)
          << ", merged away "
          << Utilities::MPI::sum(split.second, MPI_COMM_WORLD) << ", points "
          << sim->points.handler.n_global_particles() << std::endl;
  // Splitting divides by 2^dim: exact, up to the order of the sums (n eps).
  compare("refined", start, refined, 1e-13);
  check_counts("refined", *sim);

  for (const auto &cell : sim->grid.get_triangulation().active_cell_iterators())
    if (cell->is_locally_owned() && cell->level() > 0)
      cell->set_coarsen_flag();
  sim->adaptive.execute(sim->grid, sim->cells, sim->points);
  const auto merged =
    sim->adaptive.split_and_merge(sim->grid, sim->cells, sim->points, 0.);
  const Sums<dim> coarsened = sums(sim->points);
  deallog << "coarsened: points split "
          << Utilities::MPI::sum(merged.first, MPI_COMM_WORLD)
          << ", merged away "
          << Utilities::MPI::sum(merged.second, MPI_COMM_WORLD) << ", points "
          << sim->points.handler.n_global_particles() << std::endl;
  compare("coarsened", refined, coarsened, 1e-13);
  check_counts("coarsened", *sim);
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
