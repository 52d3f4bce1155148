// The HDF5 frames and their XDMF record (doc/output.md).
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/file_tools.h>
#include <impm/postprocess/hdf5_writer.h>

#include <hdf5.h>

#include <algorithm>
#include <utility>
#include <cstdio>
#include <iomanip>
#include <sstream>

namespace impm
{
  namespace HDF5
  {
    namespace
    {
      /// The innermost message of HDF5's error stack (its own printing is
      /// off: the run's message comes first, doc/output.md).
      std::string
      hdf5_reason()
      {
        std::string reason;
        H5Ewalk2(
          H5E_DEFAULT,
          H5E_WALK_DOWNWARD,
          [](unsigned int, const H5E_error2_t *error, void *data) -> herr_t {
            auto &text = *static_cast<std::string *>(data);
            if (text.empty() && error->desc != nullptr)
              text = error->desc;
            return 0;
          },
          &reason);
        return reason.empty() ? "unknown HDF5 error" : reason;
      }

      /// One dataset of @p global_rows x @p columns, this rank's rows from
      /// @p first_row on (collective: every rank calls it, with or without
      /// rows). Deflate at level 1 after the byte shuffle: the floats'
      /// exponents and the rising node numbers compress several times.
      template <typename T>
      void
      write_dataset(const hid_t           file,
                    const std::string    &name,
                    const std::uint64_t   global_rows,
                    const unsigned int    columns,
                    const std::uint64_t   first_row,
                    const std::vector<T> &data)
      {
        const hid_t memory_type =
          std::is_same_v<T, float> ? H5T_NATIVE_FLOAT : H5T_NATIVE_INT64;
        const hid_t file_type =
          std::is_same_v<T, float> ? H5T_IEEE_F32LE : H5T_STD_I64LE;
        const hsize_t dims[2] = {global_rows, columns};
        const hsize_t local_rows = data.size() / columns;
        // Chunks of about 1 MB of values, never more rows than the dataset.
        const hsize_t chunk[2] = {
          std::max<hsize_t>(1,
                            std::min<hsize_t>(global_rows,
                                              (1u << 18) / columns)),
          columns};
        const hid_t space    = H5Screate_simple(2, dims, nullptr);
        const hid_t creation = H5Pcreate(H5P_DATASET_CREATE);
        H5Pset_chunk(creation, 2, chunk);
        H5Pset_shuffle(creation);
        H5Pset_deflate(creation, 1);
        const hid_t dataset = H5Dcreate2(file,
                                         name.c_str(),
                                         file_type,
                                         space,
                                         H5P_DEFAULT,
                                         creation,
                                         H5P_DEFAULT);
        H5Pclose(creation);
        if (dataset < 0)
          {
            H5Sclose(space);
            throw OutputError("HDF5 could not create the dataset " + name +
                              ": " + hdf5_reason());
          }
        const hsize_t start[2] = {first_row, 0};
        const hsize_t count[2] = {local_rows, columns};
        const hid_t   memory   = H5Screate_simple(2, count, nullptr);
        if (local_rows > 0)
          H5Sselect_hyperslab(
            space, H5S_SELECT_SET, start, nullptr, count, nullptr);
        else
          {
            H5Sselect_none(space);
            H5Sselect_none(memory);
          }
        // Filtered datasets are written collectively by parallel HDF5.
        const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
        H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
        const T      none   = T();
        const herr_t status = H5Dwrite(dataset,
                                       memory_type,
                                       memory,
                                       space,
                                       transfer,
                                       local_rows > 0 ? data.data() : &none);
        H5Pclose(transfer);
        H5Sclose(memory);
        H5Sclose(space);
        H5Dclose(dataset);
        if (status < 0)
          throw OutputError("HDF5 could not write the dataset " + name + ": " +
                            hdf5_reason());
      }

      /// XDMF's (VTK's) vertex order from deal.II's lexicographic one.
      std::vector<unsigned int>
      xdmf_vertex_order(const unsigned int nodes_per_cell)
      {
        if (nodes_per_cell == 4)
          return {0, 1, 3, 2};
        if (nodes_per_cell == 8)
          return {0, 1, 3, 2, 4, 5, 7, 6};
        std::vector<unsigned int> order(nodes_per_cell);
        for (unsigned int v = 0; v < nodes_per_cell; ++v)
          order[v] = v;
        return order;
      }
    } // namespace

    template <int dim>
    Frame
    write_frame(const Piece       &piece,
                const std::string &directory,
                const std::string &base,
                const double       time,
                MPI_Comm           comm)
    {
      const unsigned int  per_cell = piece.nodes_per_cell;
      const std::uint64_t n_nodes  = piece.location.size() / 3;
      const std::uint64_t n_cells  = piece.cell_vertices.size() / per_cell;
      // This rank's first node and cell, and the totals.
      std::uint64_t local[2] = {n_nodes, n_cells}, first[2] = {0, 0};
      MPI_Exscan(local, first, 2, MPI_UINT64_T, MPI_SUM, comm);
      if (Utilities::MPI::this_mpi_process(comm) == 0)
        first[0] = first[1] = 0; // MPI_Exscan leaves rank 0's undefined
      Frame frame;
      frame.time           = time;
      frame.file           = base + ".h5";
      frame.n_nodes        = Utilities::MPI::sum(n_nodes, comm);
      frame.n_cells        = Utilities::MPI::sum(n_cells, comm);
      frame.nodes_per_cell = per_cell;
      frame.dim            = dim;
      if (frame.n_cells == 0)
        return frame;

      std::vector<float> nodes(dim * n_nodes);
      for (std::uint64_t i = 0; i < n_nodes; ++i)
        for (unsigned int d = 0; d < dim; ++d)
          nodes[dim * i + d] = piece.location[3 * i + d];
      // Every rank's first node, for the vertices other ranks write.
      std::vector<std::uint64_t> first_node;
      if (piece.vertices_across_ranks)
        {
          first_node = Utilities::MPI::all_gather(comm, n_nodes);
          std::uint64_t sum = 0;
          for (auto &n : first_node)
            sum += std::exchange(n, sum);
        }
      const auto                order = xdmf_vertex_order(per_cell);
      std::vector<std::int64_t> cells(piece.cell_vertices.size());
      for (std::uint64_t c = 0; c < n_cells; ++c)
        for (unsigned int v = 0; v < per_cell; ++v)
          {
            const std::size_t i = per_cell * c + order[v];
            cells[per_cell * c + v] =
              (first_node.empty() ? first[0] :
                                    first_node[piece.cell_vertex_ranks[i]]) +
              piece.cell_vertices[i];
          }
      for (const auto &[fields, on_cells] :
           {std::make_pair(&piece.node_fields, false),
            std::make_pair(&piece.cell_fields, true)})
        for (const VTU::Field &field : *fields)
          frame.attributes.push_back(
            {field.name, field.n_components, on_cells, false});
      if (piece.with_ids)
        frame.attributes.push_back({"id", 1, false, true});

      const std::string path      = directory + "/" + frame.file;
      const std::string temporary = path + ".tmp";
      collective_write(comm, [&]() {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
        H5Pset_fapl_mpio(access, comm, MPI_INFO_NULL);
        const hid_t file =
          H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
        H5Pclose(access);
        if (file < 0)
          throw OutputError("HDF5 could not create " + temporary + ": " +
                            hdf5_reason());
        try
          {
            write_dataset(file, "nodes", frame.n_nodes, dim, first[0], nodes);
            write_dataset(
              file, "cells", frame.n_cells, per_cell, first[1], cells);
            for (const VTU::Field &field : piece.node_fields)
              write_dataset(file,
                            field.name,
                            frame.n_nodes,
                            field.n_components,
                            first[0],
                            field.values);
            for (const VTU::Field &field : piece.cell_fields)
              write_dataset(file,
                            field.name,
                            frame.n_cells,
                            field.n_components,
                            first[1],
                            field.values);
            if (piece.with_ids)
              write_dataset(file, "id", frame.n_nodes, 1, first[0], piece.ids);
          }
        catch (...)
          {
            H5Fclose(file);
            throw;
          }
        if (H5Fclose(file) < 0)
          throw OutputError("HDF5 could not close " + temporary + ": " +
                            hdf5_reason());
      });
      collective_write(comm, [&]() {
        if (Utilities::MPI::this_mpi_process(comm) == 0 &&
            std::rename(temporary.c_str(), path.c_str()) != 0)
          throw OutputError("cannot rename " + temporary + " to " + path);
      });
      return frame;
    }

    void
    write_xdmf_record(const std::string        &path,
                      const std::vector<Frame> &frames,
                      MPI_Comm                  comm)
    {
      collective_write(comm, [&]() {
        if (Utilities::MPI::this_mpi_process(comm) != 0)
          return;
        write_file_atomically(path, [&](std::ostream &out) {
          out << "<?xml version=\"1.0\" ?>\n"
              << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
              << "<Xdmf Version=\"2.0\">\n"
              << "  <Domain>\n"
              << "    <Grid Name=\"CellTime\" GridType=\"Collection\" "
                 "CollectionType=\"Temporal\">\n";
          const auto data_item = [&](const std::string  &file,
                                     const std::string  &dataset,
                                     const std::uint64_t rows,
                                     const unsigned int  columns,
                                     const bool          integer) {
            out << "          <DataItem Dimensions=\"" << rows << " "
                << columns << "\" NumberType=\""
                << (integer ? "Int\" Precision=\"8\"" :
                              "Float\" Precision=\"4\"")
                << " Format=\"HDF\">\n"
                << "            " << file << ":/" << dataset << "\n"
                << "          </DataItem>\n";
          };
          for (const Frame &frame : frames)
            {
              if (frame.n_cells == 0)
                continue;
              // The time with the 12 digits of statistics.csv, so that the
              // frames of a short output interval stay apart.
              std::ostringstream time;
              time << std::setprecision(12) << frame.time;
              out << "      <Grid Name=\"mesh\" GridType=\"Uniform\">\n"
                  << "        <Time Value=\"" << time.str() << "\"/>\n"
                  << "        <Geometry GeometryType=\""
                  << (frame.dim == 3 ? "XYZ" : "XY") << "\">\n";
              data_item(frame.file, "nodes", frame.n_nodes, frame.dim, false);
              out << "        </Geometry>\n"
                  << "        <Topology TopologyType=\""
                  << (frame.nodes_per_cell == 1 ? "Polyvertex" :
                      frame.nodes_per_cell == 4 ? "Quadrilateral" :
                                                  "Hexahedron")
                  << "\" NumberOfElements=\"" << frame.n_cells << "\""
                  << (frame.nodes_per_cell == 1 ? " NodesPerElement=\"1\"" :
                                                  "")
                  << ">\n";
              data_item(frame.file,
                        "cells",
                        frame.n_cells,
                        frame.nodes_per_cell,
                        true);
              out << "        </Topology>\n";
              for (const Attribute &attribute : frame.attributes)
                {
                  out << "        <Attribute Name=\"" << attribute.name
                      << "\" AttributeType=\""
                      << (attribute.n_components == 1 ? "Scalar" : "Vector")
                      << "\" Center=\""
                      << (attribute.on_cells ? "Cell" : "Node") << "\">\n";
                  data_item(frame.file,
                            attribute.name,
                            attribute.on_cells ? frame.n_cells :
                                                 frame.n_nodes,
                            attribute.n_components,
                            attribute.integer);
                  out << "        </Attribute>\n";
                }
              out << "      </Grid>\n";
            }
          out << "    </Grid>\n"
              << "  </Domain>\n"
              << "</Xdmf>\n";
        });
      });
    }

    template Frame
    write_frame<1>(const Piece &, const std::string &, const std::string &, const double, MPI_Comm);
    template Frame
    write_frame<2>(const Piece &, const std::string &, const std::string &, const double, MPI_Comm);
    template Frame
    write_frame<3>(const Piece &, const std::string &, const std::string &, const double, MPI_Comm);
  } // namespace HDF5
} // namespace impm
