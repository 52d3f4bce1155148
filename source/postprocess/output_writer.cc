#include <deal.II/base/data_out_base.h>
#include <deal.II/base/exceptions.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>
#include <deal.II/grid/reference_cell.h>


#include <impm/core/exceptions.h>
#include <impm/particles/particle_properties.h>
#include <impm/postprocess/output_writer.h>
#include <impm/postprocess/hdf5_writer.h>
#include <impm/postprocess/vtu_writer.h>
#include <impm/core/file_tools.h>

// HDF5::Frame::serialize() and the containers around it.
#include <boost/archive/text_iarchive.hpp>
#include <boost/archive/text_oarchive.hpp>
#include <boost/serialization/map.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/utility.hpp>
#include <boost/serialization/vector.hpp>

#include <cstdint>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>


namespace impm
{
  namespace
  {
    std::string
    piece_name(const std::string &base, const unsigned int rank)
    {
      return base + "." + Utilities::int_to_string(rank, 4) + ".vtu";
    }

    template <typename Writer>
    void
    write_pieces_and_record(const std::string &directory,
                            const std::string &base,
                            MPI_Comm           comm,
                            const Writer      &writer)
    {
      const unsigned int rank = Utilities::MPI::this_mpi_process(comm);
      collective_write(comm, [&]() {
        write_file_atomically(directory + "/" + piece_name(base, rank),
                              [&](std::ostream &out) {
                                writer.write_vtu(out);
                              });
      });
      collective_write(comm, [&]() {
        if (rank != 0)
          return;
        std::vector<std::string> pieces;
        for (unsigned int r = 0; r < Utilities::MPI::n_mpi_processes(comm); ++r)
          pieces.push_back(piece_name(base, r));
        write_file_atomically(directory + "/" + base + ".pvtu",
                              [&](std::ostream &out) {
                                writer.write_pvtu_record(out, pieces);
                              });
      });
    }

  } // namespace

  std::string
  output_format_name(const OutputFormat format)
  {
    switch (format)
      {
        case OutputFormat::vtu:
          return "vtu";
        case OutputFormat::hdf5:
          return "hdf5";
        case OutputFormat::none:
          return "none";
      }
    return "?";
  }

  template <int dim>
  OutputWriter<dim>::OutputWriter(const std::string              &directory,
                                  MPI_Comm                        comm,
                                  const OutputFormat              format,
                                  const unsigned int              outputs_per_grid_frame,
                                  const VTU::PointFieldSelection &point_fields)
      : directory(directory)
      , communicator(comm)
      , format(format)
      , outputs_per_grid_frame(outputs_per_grid_frame)
      , point_fields(point_fields)
  {
    Assert(format != OutputFormat::none, ExcInternalError());
  }

  template <int dim>
  void
  OutputWriter<dim>::write_particles(const double               time,
                                     const std::string         &base,
                                     const MaterialPoints<dim> &points)
  {
    const unsigned int rank = Utilities::MPI::this_mpi_process(communicator);
    if (format == OutputFormat::hdf5)
      {
        VTU::PointArrays arrays = VTU::point_arrays(points, rank, point_fields);
        HDF5::Piece      piece;
        piece.location = std::move(arrays.location);
        piece.cell_vertices.resize(piece.location.size() / 3);
        std::iota(piece.cell_vertices.begin(), piece.cell_vertices.end(), 0u);
        piece.node_fields = std::move(arrays.fields);
        piece.with_ids    = arrays.with_ids;
        piece.ids         = std::move(arrays.ids);
        particle_frames.push_back(HDF5::write_frame<dim>(
          piece, directory, base, time, communicator));
        return;
      }
    // The piece array by array.
    struct Writer
    {
      const MaterialPoints<dim>      &points;
      const unsigned int              rank;
      const VTU::PointFieldSelection &fields;
      void
      write_vtu(std::ostream &out) const
      {
        VTU::write_points(out, points, rank, fields);
      }
      void
      write_pvtu_record(std::ostream                   &out,
                        const std::vector<std::string> &pieces) const
      {
        VTU::write_record(out,
                          pieces,
                          VTU::point_declarations<dim>(fields),
                          {});
      }
    };
    write_pieces_and_record(directory,
                            base,
                            communicator,
                            Writer{points, rank, point_fields});
    particle_records.emplace_back(time, base + ".pvtu");
  }

  template <int dim>
  void
  OutputWriter<dim>::write_grid(const double               time,
                                const std::string         &base,
                                const BackgroundGrid<dim> &grid,
                                const ExplicitMPM<dim>    &mpm,
                                const LevelSet<dim>       *level_set,
                                const std::vector<double> *pressure)
  {
    // The frame shows the cells where the grid carries the solution, those
    // with nodal mass at a vertex (doc/output.md): the empty rest of the
    // box costs no output, and no loop here visits it. Mass lies on the
    // vertices of the cells with points, of their neighbours (GIMP) and on
    // hanging nodes' masters, so the cells with mass at a vertex lie within
    // three rings of vertex neighbours around the cells with points (on
    // any rank).
    // The mass at the vertices on other ranks' nodes, too (the engine's
    // vector is not ghosted here; a collective copy, as DataOut makes one).
    const CellTable<dim> &table = mpm.cell_table();
    typename ExplicitMPM<dim>::Vector mass(mpm.mass);
    mass.update_ghost_values();
    std::vector<unsigned char> near(table.n_cells(), 0);
    // From the cells with points here and the ghost cells (which may hold
    // another rank's points next to this rank's cells).
    std::vector<unsigned int> candidates(mpm.occupied_cells());
    candidates.insert(candidates.end(),
                      table.ghost_cells.begin(),
                      table.ghost_cells.end());
    for (const unsigned int c : candidates)
      near[c] = 1;
    for (unsigned int ring = 0, begin = 0; ring < 3; ++ring)
      {
        const unsigned int end = candidates.size();
        for (unsigned int i = begin; i < end; ++i)
          for (auto k = table.vertex_neighbors_begin(candidates[i]);
               k != table.vertex_neighbors_end(candidates[i]);
               ++k)
            if (!near[*k])
              {
                near[*k] = 1;
                candidates.push_back(*k);
              }
        begin = end;
      }
    std::vector<unsigned int>            shown; // active cell indices
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (const unsigned int c : candidates)
      if (table.owned[c])
        {
          grid.dof_cell(table.cells[c])->get_dof_indices(dofs);
          for (const auto dof : dofs)
            if (mass(dof) > 0)
              {
                shown.push_back(table.cells[c]->active_cell_index());
                break;
              }
        }
    // In the triangulation's order, on any number of ranks.
    std::sort(shown.begin(), shown.end());
    const HDF5::Piece piece = grid_piece(
      grid, mpm, mass, shown, level_set, pressure, format == OutputFormat::hdf5);
    if (format == OutputFormat::hdf5)
      {
        grid_frames.push_back(HDF5::write_frame<dim>(
          piece, directory, base, time, communicator));
        return;
      }
    struct Writer
    {
      const HDF5::Piece &piece;
      void
      write_vtu(std::ostream &out) const
      {
        VTU::write_cells<dim>(out,
                              piece.location,
                              piece.cell_vertices,
                              piece.node_fields,
                              piece.cell_fields);
      }
      void
      write_pvtu_record(std::ostream                   &out,
                        const std::vector<std::string> &pieces) const
      {
        VTU::write_cells_record(
          out, pieces, piece.node_fields, piece.cell_fields);
      }
    };
    write_pieces_and_record(directory, base, communicator, Writer{piece});
    grid_records.emplace_back(time, base + ".pvtu");
  }

  template <int dim>
  HDF5::Piece
  OutputWriter<dim>::grid_piece(
    const BackgroundGrid<dim>               &grid,
    const ExplicitMPM<dim>                  &mpm,
    const typename ExplicitMPM<dim>::Vector &mass,
    const std::vector<unsigned int>         &shown,
    const LevelSet<dim>                     *level_set,
    const std::vector<double>               *pressure,
    const bool                               one_file) const
  {
    // Each vertex once (numbered in the order the cells reach it), the
    // nodal fields at it, the cell fields once per cell (doc/output.md).
    // In one file for all ranks (HDF5) a vertex on the boundary between
    // ranks' cells is written once too, by the rank that owns its dofs:
    // the others ask it for its number there.
    constexpr unsigned int per_cell = 1u << dim;
    const unsigned int     width    = dim == 1 ? 1 : 3;
    const CellTable<dim>  &table    = mpm.cell_table();
    typename ExplicitMPM<dim>::Vector velocity(mpm.velocity_new);
    velocity.update_ghost_values();
    HDF5::Piece piece;
    piece.nodes_per_cell = per_cell;
    piece.cell_vertices.reserve(per_cell * shown.size());
    piece.node_fields = {{"velocity", width, {}}, {"nodal_mass", 1, {}}};
    piece.cell_fields = {{"refinement_level", 1, {}}, {"rank", 1, {}}};
    auto &node_fields = piece.node_fields;
    auto &cell_fields = piece.cell_fields;
    if (level_set != nullptr && pressure != nullptr)
      for (const char *name : {"pressure", "level_set", "cell_type"})
        cell_fields.push_back({name, 1, {}});
    // A vertex by the dof of its first component: its number here.
    std::map<types::global_dof_index, unsigned int> number;
    const auto add_node = [&](const types::global_dof_index *dofs,
                              const double                  *x) {
      const auto [entry, added] = number.emplace(dofs[0], number.size());
      if (added)
        {
          for (unsigned int d = 0; d < 3; ++d)
            piece.location.push_back(d < dim ? x[d] : 0.);
          for (unsigned int d = 0; d < width; ++d)
            node_fields[0].values.push_back(d < dim ? velocity(dofs[d]) : 0.);
          // The lumped mass is the same in each component's dof: a scalar.
          node_fields[1].values.push_back(mass(dofs[0]));
        }
      return entry->second;
    };
    // The ranks' ranges of dofs (contiguous per rank, in rank order).
    const unsigned int this_rank = Utilities::MPI::this_mpi_process(communicator);
    const bool shared = one_file && Utilities::MPI::n_mpi_processes(communicator) > 1;
    std::vector<std::pair<types::global_dof_index, types::global_dof_index>>
      ranges;
    if (shared)
      ranges = Utilities::MPI::all_gather(communicator,
                                          mass.get_partitioner()->local_range());
    // The last rank whose range starts at or before the dof (ranks without
    // dofs have empty ranges and are passed over).
    const auto owner = [&](const types::global_dof_index dof) {
      const auto after = std::upper_bound(
        ranges.begin(),
        ranges.end(),
        dof,
        [](const types::global_dof_index d, const auto &range) {
          return d < range.first;
        });
      Assert(after != ranges.begin() && dof < (after - 1)->second,
             ExcInternalError());
      return static_cast<unsigned int>(after - ranges.begin() - 1);
    };
    // Per owner: the vertices asked for (dim dofs and 3 coordinates each);
    // per vertex asked for, its slot in its owner's list.
    std::map<unsigned int, std::vector<double>>  requests;
    std::map<types::global_dof_index, unsigned> asked;
    for (const unsigned int c : shown)
      {
        const auto &cell     = table.cells[c];
        const auto  dof_cell = grid.dof_cell(cell);
        for (unsigned int v = 0; v < per_cell; ++v)
          {
            std::array<types::global_dof_index, dim> dofs;
            for (unsigned int d = 0; d < dim; ++d)
              dofs[d] = dof_cell->vertex_dof_index(v, d);
            std::array<double, 3> x = {{0, 0, 0}};
            for (unsigned int d = 0; d < dim; ++d)
              x[d] = cell->vertex(v)[d];
            const unsigned int rank = shared ? owner(dofs[0]) : this_rank;
            if (shared)
              piece.cell_vertex_ranks.push_back(rank);
            if (rank == this_rank)
              {
                piece.cell_vertices.push_back(add_node(dofs.data(), x.data()));
                continue;
              }
            auto &list                = requests[rank];
            const auto [entry, added] = asked.emplace(
              dofs[0], static_cast<unsigned>(list.size() / (dim + 3)));
            if (added)
              {
                list.insert(list.end(), dofs.begin(), dofs.end());
                list.insert(list.end(), x.begin(), x.end());
              }
            piece.cell_vertices.push_back(entry->second);
          }
        cell_fields[0].values.push_back(grid.refinement_level(cell));
        cell_fields[1].values.push_back(cell->subdomain_id());
        if (cell_fields.size() > 2)
          {
            cell_fields[2].values.push_back(
              c < pressure->size() ? (*pressure)[c] : 0.);
            cell_fields[3].values.push_back(
              c < level_set->phi.size() ? level_set->phi[c] : 0.);
            cell_fields[4].values.push_back(
              c < level_set->type.size() ?
                static_cast<double>(level_set->type[c]) :
                0.);
          }
      }
    piece.vertices_across_ranks = shared;
    if (shared)
      {
        // The owners add the vertices asked for (after their own) and
        // answer with their numbers; every rank takes part.
        std::map<unsigned int, std::vector<double>> answers;
        for (const auto &[rank, list] :
             Utilities::MPI::some_to_some(communicator, requests))
          for (std::size_t i = 0; i < list.size(); i += dim + 3)
            {
              std::array<types::global_dof_index, dim> dofs;
              for (unsigned int d = 0; d < dim; ++d)
                dofs[d] = static_cast<types::global_dof_index>(list[i + d]);
              answers[rank].push_back(add_node(dofs.data(), &list[i + dim]));
            }
        const auto numbers = Utilities::MPI::some_to_some(communicator, answers);
        for (std::size_t i = 0; i < piece.cell_vertices.size(); ++i)
          if (piece.cell_vertex_ranks[i] != this_rank)
            piece.cell_vertices[i] = static_cast<unsigned int>(
              numbers.at(piece.cell_vertex_ranks[i])[piece.cell_vertices[i]]);
      }
    return piece;
  }

  template <int dim>
  void
  OutputWriter<dim>::write(const double               time,
                           const BackgroundGrid<dim> &grid,
                           const MaterialPoints<dim> &points,
                           const ExplicitMPM<dim>    &mpm,
                           const LevelSet<dim>       *level_set,
                           const std::vector<double> *pressure,
                           const bool                 with_grid)
  {
    // A grid frame has the number of the output it belongs to.
    const std::string number = Utilities::int_to_string(counter++, 5);
    write_particles(time, "particles_" + number, points);
    if (with_grid)
      write_grid(time, "grid_" + number, grid, mpm, level_set, pressure);
    if (format == OutputFormat::hdf5)
      {
        // Rewritten at every output, so the record lists all frames so far.
        HDF5::write_xdmf_record(directory + "/particles.xdmf",
                                particle_frames,
                                communicator);
        HDF5::write_xdmf_record(directory + "/grid.xdmf",
                                grid_frames,
                                communicator);
        return;
      }
    collective_write(communicator, [&]() {
      if (Utilities::MPI::this_mpi_process(communicator) != 0)
        return;
      write_file_atomically(directory + "/particles.pvd",
                            [&](std::ostream &out) {
                              DataOutBase::write_pvd_record(out,
                                                            particle_records);
                            });
      write_file_atomically(directory + "/grid.pvd", [&](std::ostream &out) {
        DataOutBase::write_pvd_record(out, grid_records);
      });
    });
  }

  template <int dim>
  void
  OutputWriter<dim>::save(SavedState &state) const
  {
    state.set("output/counter", double(counter));
    // vtu: the PVD records (time and file name of each frame; the names
    // have no spaces).
    std::vector<double> times;
    std::string         particle_files, grid_files;
    for (unsigned int i = 0; i < particle_records.size(); ++i)
      {
        times.push_back(particle_records[i].first);
        particle_files += (i ? " " : "") + particle_records[i].second;
        grid_files += (i ? " " : "") + grid_records[i].second;
      }
    state.set("output/record_times", times);
    state.set_string("output/particle_files", particle_files);
    state.set_string("output/grid_files", grid_files);
    // hdf5: the frames of the XDMF records (file names, sizes, fields of
    // each frame), serialized by boost; one line of text.
    std::ostringstream xdmf;
    {
      boost::archive::text_oarchive archive(xdmf);
      archive << particle_frames << grid_frames;
    }
    state.set_string("output/hdf5_frames", xdmf.str());
  }

  template <int dim>
  void
  OutputWriter<dim>::load(const SavedState &state)
  {
    counter = static_cast<unsigned int>(state.get_count(
      "output/counter", std::numeric_limits<unsigned int>::max()));
    const auto times = state.get_vector("output/record_times");
    const auto particle_files =
      Utilities::split_string_list(state.get_string("output/particle_files"),
                                   ' ');
    const auto grid_files =
      Utilities::split_string_list(state.get_string("output/grid_files"), ' ');
    if (particle_files.size() != times.size() ||
        grid_files.size() != times.size())
      throw InputError("the checkpoint " + state.source() +
                       ": the output records have " +
                       std::to_string(times.size()) + " times, " +
                       std::to_string(particle_files.size()) +
                       " particle files and " +
                       std::to_string(grid_files.size()) + " grid files.");
    particle_records.clear();
    grid_records.clear();
    for (unsigned int i = 0; i < times.size(); ++i)
      {
        particle_records.emplace_back(times[i], particle_files[i]);
        grid_records.emplace_back(times[i], grid_files[i]);
      }
    particle_frames.clear();
    grid_frames.clear();
    std::istringstream xdmf(state.get_string("output/hdf5_frames"));
    try
      {
        boost::archive::text_iarchive archive(xdmf);
        archive >> particle_frames >> grid_frames;
      }
    catch (const std::exception &)
      {
        throw InputError("the checkpoint " + state.source() +
                         ": the entry <output/hdf5_frames> is not "
                         "readable.");
      }
  }

  template class OutputWriter<1>;
  template class OutputWriter<2>;
  template class OutputWriter<3>;
} // namespace impm
