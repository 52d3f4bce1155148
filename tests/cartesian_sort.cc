// MaterialPoints::sort_into_cells (the Cartesian sort: reference locations
// by arithmetic, moved points searched among the cells that share a vertex
// with their old cell, sent to the owner of a ghost cell) against deal.II's
// general ParticleHandler::sort_particles_into_subdomains_and_cells on the
// same points: a block of 2^dim points per cell on a grid with hanging nodes
// (static refinement of the left half), every point displaced by a random
// vector of up to 0.45 of a coarse cell (0.9 of a fine one), twice.
//
// Independent fact checked: deal.II's sort, on a copy of the points, puts
// every point (by id) into the same cell, with the same reference location
// (to 1e-12) and the same properties (exactly); and the points that crossed
// to another rank (mpirun=2) are counted, so that path is exercised.
#include <deal.II/particles/particle_handler.h>

#include <impm/particle_properties.h>

#include <map>
#include <random>

#include "tests.h"

template <int dim>
struct Located
{
  CellId              cell;
  Point<dim>          reference;
  std::vector<double> properties;
  unsigned int        rank;
};

template <int dim>
std::map<types::particle_index, Located<dim>>
gather(const Particles::ParticleHandler<dim> &handler)
{
  std::vector<std::tuple<types::particle_index,
                         std::string,
                         Point<dim>,
                         std::vector<double>>>
    local;
  for (const auto &p : handler)
    {
      const auto props = p.get_properties();
      local.emplace_back(p.get_id(),
                         p.get_surrounding_cell()->id().to_string(),
                         p.get_reference_location(),
                         std::vector<double>(props.begin(), props.end()));
    }
  std::map<types::particle_index, Located<dim>> all;
  const auto gathered = Utilities::MPI::all_gather(MPI_COMM_WORLD, local);
  for (unsigned int rank = 0; rank < gathered.size(); ++rank)
    for (const auto &[id, cell, reference, props] : gathered[rank])
      all.emplace(id, Located<dim>{CellId(cell), reference, props, rank});
  return all;
}

template <int dim>
void
check()
{
  using Props = impm::ParticleProperties<dim>;
  std::ostringstream prm;
  prm << "set Dimension = " << dim << "\n"
      << "subsection Grid\n"
      << "  set Lower corner = " << (dim == 2 ? "0,0" : "0,0,0") << "\n"
      << "  set Upper corner = " << (dim == 2 ? "1,1" : "1,1,1") << "\n"
      << "  set Cell size = 0.125\n"
      << "  subsection Static refinement\n"
      << "    set Levels = 1\n"
      << "    subsection Region\n"
      << "      set Function expression = x < 0.5 ? 1 : 0\n"
      << "    end\n"
      << "  end\n"
      << "end\n"
      << "subsection Material points\n"
      << "  set Particles per cell = 2\n"
      << "  subsection Region\n"
      << "    set Function expression = "
      << (dim == 2 ? "x > 0.2 && x < 0.8 && y > 0.2 && y < 0.8"
                   : "x > 0.2 && x < 0.8 && y > 0.2 && y < 0.8 && z > 0.2 && "
                     "z < 0.8")
      << " ? 1 : 0\n"
      << "  end\n"
      << "end\n"
      << "subsection Postprocess\n"
      << "  set Output format = none\n"
      << "end\n";
  std::ostringstream progress;
  auto               sim = make_simulator<dim>(prm.str(), "run", progress);
  sim->setup();
  auto &points = sim->points;

  std::mt19937                           rng(11 + dim);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (auto &p : points.handler)
    for (unsigned int i = 0; i < Props::n_properties; ++i)
      p.get_properties()[i] = uniform(rng);

  bool         all_same = true;
  unsigned int n_moved = 0, n_points = 0, n_crossed = 0;
  for (unsigned int round = 0; round < 2; ++round)
    {
      // The same displacement for every rank count: drawn from the id.
      for (auto &p : points.handler)
        {
          std::mt19937 point_rng(1000 * round + p.get_id());
          Point<dim>   x = p.get_location();
          for (unsigned int d = 0; d < dim; ++d)
            x[d] += 0.45 * 0.125 * uniform(point_rng);
          p.set_location(x);
        }
      // deal.II's sort on a copy of the points.
      Particles::ParticleHandler<dim> reference(sim->grid.get_triangulation(),
                                                sim->grid.mapping,
                                                Props::n_properties);
      for (const auto &p : points.handler)
        reference.insert_particle(p.get_location(),
                                  p.get_reference_location(),
                                  p.get_id(),
                                  p.get_surrounding_cell(),
                                  p.get_properties());
      reference.update_cached_numbers();
      const auto before = gather(points.handler);

      reference.sort_particles_into_subdomains_and_cells();
      points.sort_into_cells(sim->grid, sim->cells, 0.);

      const auto ours   = gather(points.handler);
      const auto theirs = gather(reference);
      all_same          = all_same && ours.size() == theirs.size() &&
                 ours.size() == before.size();
      for (const auto &[id, a] : ours)
        {
          const auto b = theirs.find(id);
          if (b == theirs.end())
            {
              all_same = false;
              continue;
            }
          all_same = all_same && a.cell == b->second.cell &&
                     a.reference.distance(b->second.reference) < 1e-12 &&
                     a.properties == b->second.properties;
          const auto &old = before.at(id);
          n_moved += !(old.cell == a.cell);
          n_crossed += old.rank != a.rank;
        }
      n_points += ours.size();
    }
  deallog << "dim " << dim << ": " << n_points << " point sorts, " << n_moved
          << " to another cell"
          << (Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1
                ? std::string(", crossed to another rank: ") +
                    (n_crossed > 0 ? "some" : "none")
                : std::string())
          << "; same cells, reference locations and properties as deal.II's "
             "sort: "
          << yes_no(all_same) << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
