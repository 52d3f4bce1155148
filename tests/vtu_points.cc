// The points' VTU piece (doc/output.md), written array by array from the
// particle handler: read back here, independently of the writer (the XML
// parsed by hand, base64 by deal.II's Utilities::decode_base64, the block
// by zlib), and compared with the points of the run's last frame, point by
// point in the handler's order: every array has one value per point (3
// components for the points and the velocity), the cells are VTK vertices
// 0 .. n-1, and each value equals the point's own (location, velocity, the
// pressure -tr(sigma)/dim, the stress, material id, rank, id) rounded to
// Float32. On 1 and 2 ranks (each rank reads its own piece).
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/particles/particle_properties.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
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
  std::string newest;
  for (const auto &entry : std::filesystem::directory_iterator("vtu_points"))
    {
      const std::string name = entry.path().filename().string();
      if (name.rfind("particles_", 0) == 0 &&
          name.find("." + Utilities::int_to_string(rank, 4) + ".vtu") !=
            std::string::npos &&
          name > newest)
        newest = name;
    }
  std::ifstream      in("vtu_points/" + newest);
  std::ostringstream text;
  text << in.rdbuf();
  const auto arrays = read_arrays(text.str());

  const auto        &handler = sim->get_points().handler;
  const unsigned int n       = handler.n_locally_owned_particles();
  const auto         points  = as<float>(arrays.at("points"));
  const auto         velocity     = as<float>(arrays.at("velocity"));
  const auto         pressure     = as<float>(arrays.at("pressure"));
  const auto         stress_xy    = as<float>(arrays.at("stress_xy"));
  const auto         id           = as<float>(arrays.at("id"));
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
            float(p.get_id()),
            float(rank)};
          const float written[] = {points[3 * i],
                                   points[3 * i + 1],
                                   points[3 * i + 2],
                                   velocity[3 * i],
                                   velocity[3 * i + 1],
                                   velocity[3 * i + 2],
                                   pressure[i],
                                   stress_xy[i],
                                   id[i],
                                   ranks[i]};
          for (unsigned int k = 0; k < 10; ++k)
            wrong += expected[k] != written[k];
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
}
