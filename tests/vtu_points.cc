// The points' VTU piece (doc/output.md), written array by array from the
// particle handler: read back here, independently of the writer (the XML
// parsed by hand, base64 by deal.II's Utilities::decode_base64, the block
// by zlib), and compared with the points of the run's last frame, point by
// point in the handler's order: every array has one value per point (3
// components for the points and the velocity), the cells are VTK vertices
// 0 .. n-1, and each value equals the point's own (location, velocity, the
// pressure -tr(sigma)/dim, the stress, material id, rank, id) rounded to
// Float32. The grid's piece of the same frame (written directly, each vertex
// once, the cell fields as VTK CellData) is read back too and compared with
// the run's grid: its cells are exactly the owned cells with nodal mass at
// a vertex, each a VTK quad whose vertices are the cell's in VTK's order,
// no vertex is written twice, and every value equals the engine's nodal
// velocity and mass (a scalar) at that vertex and the cell's refinement level, rank,
// pressure, level set and type, rounded to Float32. On 1 and 2 ranks (each
// rank reads its own pieces).
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/methods/interface.h>
#include <impm/particles/particle_properties.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <zlib.h>

#include "tests.h"

namespace
{
  // name -> the decoded bytes of each DataArray of @p text.
  std::map<std::string, std::vector<unsigned char>>
  read_arrays(const std::string &text)
  {
    std::map<std::string, std::vector<unsigned char>> arrays;
    std::size_t pos = 0;
    while ((pos = text.find("<DataArray", pos)) != std::string::npos)
      {
        const std::size_t tag_end = text.find('>', pos);
        const std::string tag     = text.substr(pos, tag_end - pos);
        std::string       name    = "points";
        if (const auto n = tag.find("Name=\""); n != std::string::npos)
          name = tag.substr(n + 6, tag.find('"', n + 6) - n - 6);
        const std::size_t end = text.find("</DataArray>", tag_end);
        std::string       data;
        for (std::size_t i = tag_end + 1; i < end; ++i)
          if (!std::isspace(static_cast<unsigned char>(text[i])))
            data += text[i];
        const auto header = Utilities::decode_base64(data.substr(0, 24));
        std::uint32_t h[4];
        std::memcpy(h, header.data(), sizeof(h));
        const auto block = Utilities::decode_base64(data.substr(24));
        std::vector<unsigned char> raw(h[1]);
        uLongf                     size = h[1];
        const int status = uncompress(raw.data(), &size, block.data(), h[3]);
        if (status != Z_OK || size != h[1] || h[0] != 1)
          raw.clear();
        arrays[name] = raw;
        pos          = end;
      }
    return arrays;
  }

  template <typename T>
  std::vector<T>
  as(const std::vector<unsigned char> &bytes)
  {
    std::vector<T> values(bytes.size() / sizeof(T));
    std::memcpy(values.data(), bytes.data(), values.size() * sizeof(T));
    return values;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  constexpr int dim = 2;
  using Props       = impm::ParticleProperties<dim>;
  const std::string prm = R"(
set Dimension = 2
set Method    = iMPM
set End time  = 0.05
subsection Grid
  set Upper corner = 1, 0.6
  set Cell size    = 0.05
end
subsection Material
  set Model     = Newtonian fluid
  set Density   = 1000
  set Viscosity = 1e-3
end
subsection Material points
  set Particles per cell = 2
  subsection Region
    set Function expression = (x < 0.4 && y < 0.3) ? 1 : 0
  end
end
subsection Gravity
  set Vector = 0, -9.81
end
subsection Postprocess
  set Output interval = 0.025
  set Output format   = vtu
end
)";
  std::ostringstream progress;
  auto               sim = make_simulator<dim>(prm, "vtu_points", progress);
  sim->run();
  const MPI_Comm     comm = MPI_COMM_WORLD;
  const unsigned int rank = Utilities::MPI::this_mpi_process(comm);

  // The newest frame of this rank.
  const auto newest_arrays = [rank](const std::string &prefix) {
    std::string newest;
    for (const auto &entry :
         std::filesystem::directory_iterator("vtu_points"))
      {
        const std::string name = entry.path().filename().string();
        if (name.rfind(prefix, 0) == 0 &&
            name.find("." + Utilities::int_to_string(rank, 4) + ".vtu") !=
              std::string::npos &&
            name > newest)
          newest = name;
      }
    std::ifstream      in("vtu_points/" + newest);
    std::ostringstream text;
    text << in.rdbuf();
    return read_arrays(text.str());
  };
  const auto arrays = newest_arrays("particles_");

  const auto        &handler = sim->get_points().handler;
  const unsigned int n       = handler.n_locally_owned_particles();
  const auto         points  = as<float>(arrays.at("points"));
  const auto         velocity     = as<float>(arrays.at("velocity"));
  const auto         pressure     = as<float>(arrays.at("pressure"));
  const auto         stress_xy    = as<float>(arrays.at("stress_xy"));
  const auto         id = as<std::int64_t>(arrays.at("id"));
  const auto         ranks        = as<float>(arrays.at("rank"));
  const auto         connectivity = as<std::int32_t>(arrays.at("connectivity"));
  const auto         offsets      = as<std::int32_t>(arrays.at("offsets"));
  const auto         types        = as<std::uint8_t>(arrays.at("types"));
  bool sizes = points.size() == 3 * n && velocity.size() == 3 * n &&
               pressure.size() == n && stress_xy.size() == n &&
               id.size() == n && connectivity.size() == n &&
               offsets.size() == n && types.size() == n;
  bool         cells = sizes;
  unsigned int wrong = 0;
  if (sizes)
    {
      unsigned int i = 0;
      for (const auto &p : handler)
        {
          cells = cells && connectivity[i] == static_cast<int>(i) &&
                  offsets[i] == static_cast<int>(i + 1) && types[i] == 1;
          const auto q = p.get_properties();
          const auto sigma =
            impm::read_symmetric_tensor<dim>(&q[Props::stress]);
          const float expected[] = {
            float(p.get_location()[0]),
            float(p.get_location()[1]),
            0.f,
            float(q[Props::velocity]),
            float(q[Props::velocity + 1]),
            0.f,
            float(-trace(sigma) / dim),
            float(q[Props::stress + 2]),
            float(rank)};
          const float written[] = {points[3 * i],
                                   points[3 * i + 1],
                                   points[3 * i + 2],
                                   velocity[3 * i],
                                   velocity[3 * i + 1],
                                   velocity[3 * i + 2],
                                   pressure[i],
                                   stress_xy[i],
                                   ranks[i]};
          for (unsigned int k = 0; k < 9; ++k)
            wrong += expected[k] != written[k];
          wrong += id[i] != static_cast<std::int64_t>(p.get_id());
          ++i;
        }
    }
  deallog << "points in the frames: "
          << Utilities::MPI::sum(n, comm) << "; every array one value per "
          << "point: " << yes_no(Utilities::MPI::min(int(sizes), comm) == 1)
          << "; cells the vertices 0 .. n-1: "
          << yes_no(Utilities::MPI::min(int(cells), comm) == 1)
          << "; values that differ from the points' (Float32): "
          << Utilities::MPI::sum(wrong, comm) << std::endl;

  // The grid's piece.
  const auto grid_arrays = newest_arrays("grid_");
  const auto &grid  = sim->get_grid();
  const auto &table = sim->get_cells();
  auto       &mpm   = sim->get_method().transfer();
  impm::SimulationState<dim> state{grid, sim->get_points(), 0.};
  sim->get_method().fill_state(state);
  auto velocity_nodes = mpm.velocity_new, mass_nodes = mpm.mass;
  velocity_nodes.update_ghost_values();
  mass_nodes.update_ghost_values();
  const auto g_points   = as<float>(grid_arrays.at("points"));
  const auto g_conn     = as<std::int32_t>(grid_arrays.at("connectivity"));
  const auto g_types    = as<std::uint8_t>(grid_arrays.at("types"));
  const auto g_velocity = as<float>(grid_arrays.at("velocity"));
  const auto g_mass     = as<float>(grid_arrays.at("nodal_mass"));
  std::map<std::string, std::vector<float>> g_cell;
  for (const char *name :
       {"refinement_level", "rank", "pressure", "level_set", "cell_type"})
    g_cell[name] = as<float>(grid_arrays.at(name));
  const unsigned int n_cells = g_types.size();

  // The cells the frame must show.
  std::map<std::pair<float, float>, unsigned int> expected_cells;
  for (const unsigned int c : table.owned_cells)
    {
      const auto dof_cell = grid.dof_cell(table.cells[c]);
      bool       mass     = false;
      for (unsigned int v = 0; v < 4; ++v)
        mass = mass || mass_nodes(dof_cell->vertex_dof_index(v, 0)) > 0;
      if (mass)
        expected_cells[{float(table.centres[c][0]),
                        float(table.centres[c][1])}] = c;
    }
  std::set<std::pair<float, float>> seen_vertices;
  for (unsigned int i = 0; 3 * i < g_points.size(); ++i)
    seen_vertices.insert({g_points[3 * i], g_points[3 * i + 1]});
  const bool unique = seen_vertices.size() == g_points.size() / 3;
  bool       same_cells = n_cells == expected_cells.size() &&
                    g_conn.size() == 4 * n_cells &&
                    g_mass.size() == g_points.size() / 3;
  unsigned int g_wrong = 0;
  const unsigned int vtk_order[4] = {0, 1, 3, 2};
  for (unsigned int k = 0; same_cells && k < n_cells; ++k)
    {
      float centre[2] = {0, 0};
      for (unsigned int v = 0; v < 4; ++v)
        for (unsigned int d = 0; d < 2; ++d)
          centre[d] += g_points[3 * g_conn[4 * k + v] + d] / 4;
      // The centre in Float32 of the vertices may differ from the cell's
      // own by an ulp: the nearest expected centre.
      unsigned int c = 0;
      float        best = 1e30f;
      for (const auto &[x, cell] : expected_cells)
        if (const float d2 = (x.first - centre[0]) * (x.first - centre[0]) +
                             (x.second - centre[1]) * (x.second - centre[1]);
            d2 < best)
          best = d2, c = cell;
      const auto &cell     = table.cells[c];
      const auto  dof_cell = grid.dof_cell(cell);
      same_cells = same_cells && g_types[k] == 9 &&
                   best < 1e-6f * float(table.extents[c][0] *
                                        table.extents[c][0]);
      for (unsigned int v = 0; v < 4; ++v)
        {
          const int          j      = g_conn[4 * k + v];
          const unsigned int dealii = vtk_order[v];
          for (unsigned int d = 0; d < 2; ++d)
            {
              g_wrong += g_points[3 * j + d] != float(cell->vertex(dealii)[d]);
              const auto i = dof_cell->vertex_dof_index(dealii, d);
              g_wrong += g_velocity[3 * j + d] != float(velocity_nodes(i));
            }
          g_wrong += g_mass[j] != float(mass_nodes(
                                    dof_cell->vertex_dof_index(dealii, 0)));
        }
      g_wrong += g_cell["refinement_level"][k] !=
                 float(grid.refinement_level(cell));
      g_wrong += g_cell["rank"][k] != float(cell->subdomain_id());
      g_wrong += g_cell["pressure"][k] != float((*state.pressure)[c]);
      g_wrong += g_cell["level_set"][k] != float(state.level_set->phi[c]);
      g_wrong += g_cell["cell_type"][k] !=
                 float(static_cast<double>(state.level_set->type[c]));
    }
  deallog << "grid cells in the frames: "
          << Utilities::MPI::sum(n_cells, comm)
          << "; the owned cells with nodal mass, as VTK quads: "
          << yes_no(Utilities::MPI::min(int(same_cells), comm) == 1)
          << "; every vertex once: "
          << yes_no(Utilities::MPI::min(int(unique), comm) == 1)
          << "; values that differ from the grid's (Float32): "
          << Utilities::MPI::sum(g_wrong, comm) << std::endl;

  // The .pvtu records, which ParaView reads first, declare the pieces'
  // arrays as the pieces hold them.
  if (rank == 0)
    {
      const auto newest_record = [](const std::string &prefix) {
        std::string newest;
        for (const auto &entry :
             std::filesystem::directory_iterator("vtu_points"))
          {
            const std::string name = entry.path().filename().string();
            if (name.rfind(prefix, 0) == 0 &&
                name.size() > 5 && name.substr(name.size() - 5) == ".pvtu" &&
                name > newest)
              newest = name;
          }
        std::ifstream      in("vtu_points/" + newest);
        std::ostringstream text;
        text << in.rdbuf();
        return text.str();
      };
      const std::string points_record = newest_record("particles_");
      const std::string grid_record   = newest_record("grid_");
      deallog << "records: id declared Int64: "
              << yes_no(points_record.find(
                          "<PDataArray type=\"Int64\" Name=\"id\"") !=
                        std::string::npos)
              << "; nodal_mass declared a scalar: "
              << yes_no(grid_record.find(
                          "Name=\"nodal_mass\" format=\"ascii\"") !=
                        std::string::npos)
              << std::endl;
    }
}
