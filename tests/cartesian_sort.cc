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
// Then MaterialPoints::compact: every point keeps its cell, reference
// location and properties bit for bit, and each rank's points end up
// stored contiguously in iteration order (checked through the addresses of
// their properties, which the moves had scattered).
#include <deal.II/particles/particle_handler.h>

#include <impm/particles/particle_properties.h>

#include <algorithm>
#include <map>
#include <random>
#include <tuple>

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
  auto &points = sim->get_points();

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
      Particles::ParticleHandler<dim> reference(
        sim->get_grid().get_triangulation(),
        sim->get_grid().mapping,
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
      points.sort_into_cells(sim->get_grid(), sim->get_cells(), 0.);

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

  // MaterialPoints::compact: the same points afterwards (cell, reference
  // location and properties exactly, on the same rank), and each rank's
  // points stored contiguously in the order of iteration, which the moves
  // above have broken.
  const auto contiguous = [&]() {
    bool          yes  = true;
    const double *last = nullptr;
    for (const auto &p : points.handler)
      {
        const double *here = p.get_properties().data();
        yes  = yes && (last == nullptr || here == last + Props::n_properties);
        last = here;
      }
    return Utilities::MPI::min(yes ? 1 : 0, MPI_COMM_WORLD) == 1;
  };
  // The last sort compacted already (most points moved): scatter the
  // memory again by removing a third of the points and inserting them
  // into their cells again (into the freed slots, in reverse).
  {
    std::vector<typename Particles::ParticleHandler<dim>::particle_iterator>
      out;
    std::vector<std::tuple<Point<dim>,
                           Point<dim>,
                           types::particle_index,
                           typename Triangulation<dim>::active_cell_iterator,
                           std::vector<double>>>
      copies;
    for (auto p = points.handler.begin(); p != points.handler.end(); ++p)
      if (p->get_id() % 3 == 0)
        {
          out.push_back(p);
          const auto props = p->get_properties();
          copies.emplace_back(p->get_location(),
                              p->get_reference_location(),
                              p->get_id(),
                              p->get_surrounding_cell(),
                              std::vector<double>(props.begin(), props.end()));
        }
    points.handler.remove_particles(out);
    for (const auto &[x, xi, id, cell, props] : copies)
      points.handler.insert_particle(x, xi, id, cell, props);
    points.handler.update_cached_numbers();
  }
  const bool before_compaction = contiguous();
  const auto before            = gather(points.handler);
  points.compact(sim->get_cells());
  const auto after = gather(points.handler);
  // (and the handler's cached counts)
  bool same = after.size() == before.size() &&
              points.handler.n_global_particles() == after.size() &&
              Utilities::MPI::min(points.handler.n_locally_owned_particles() ==
                                      static_cast<unsigned int>(
                                        std::distance(points.handler.begin(),
                                                      points.handler.end()))
                                    ? 1
                                    : 0,
                                  MPI_COMM_WORLD) == 1;
  for (const auto &[id, a] : after)
    {
      const auto b = before.find(id);
      same         = same && b != before.end() && a.cell == b->second.cell &&
             a.reference == b->second.reference &&
             a.properties == b->second.properties && a.rank == b->second.rank;
    }
  // The handler's list of cells in the triangulation's order, which
  // MaterialPoints::occupied_cells relies on to skip its sort.
  bool         in_order = true;
  unsigned int last     = 0;
  for (const auto &p : points.handler)
    {
      const unsigned int c = p.get_surrounding_cell()->active_cell_index();
      in_order             = in_order && c >= last;
      last                 = c;
    }
  deallog << "dim " << dim << ": compaction keeps every point: " << yes_no(same)
          << "; stored contiguously before: " << yes_no(before_compaction)
          << ", after: " << yes_no(contiguous()) << "; cells in order: "
          << yes_no(Utilities::MPI::min(in_order ? 1 : 0, MPI_COMM_WORLD) == 1)
          << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
