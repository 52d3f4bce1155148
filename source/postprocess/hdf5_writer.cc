// The HDF5 frames and their XDMF record (doc/output.md).
#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/file_tools.h>
#include <impm/postprocess/hdf5_writer.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>

namespace impm
{
  namespace HDF5
  {
    template <int patch_dim, int spacedim>
    XDMFEntry
    write_frame(const DataOutInterface<patch_dim, spacedim> &writer,
                const std::string                           &directory,
                const std::string                           &base,
                const double                                 time,
                MPI_Comm                                     comm)
    {
      // Duplicate vertices are kept: DataOut writes cell fields as the
      // values at each cell's own vertices, and merging the vertices of
      // neighbouring cells would keep only one cell's value there. This
      // also makes the sizes independent of the partition.
      DataOutBase::DataOutFilter filter(
        DataOutBase::DataOutFilterFlags(/*filter_duplicate_vertices*/ false,
                                        /*xdmf_hdf5_output*/ true));
      writer.write_filtered_data(filter);

      // deal.II 9.4 hands HDF5 a null buffer on a rank without nodes, where
      // H5Dwrite fails on that rank alone and the others wait forever in
      // the collective calls; so only the ranks with nodes write.
      const bool         has_nodes = filter.n_nodes() > 0;
      const unsigned int rank      = Utilities::MPI::this_mpi_process(comm);
      if (Utilities::MPI::sum(has_nodes ? 1U : 0U, comm) == 0)
        return XDMFEntry();
      MPI_Comm writers = MPI_COMM_NULL;
      MPI_Comm_split(comm, has_nodes ? 0 : MPI_UNDEFINED, rank, &writers);

      const std::string name      = base + ".h5";
      const std::string path      = directory + "/" + name;
      const std::string temporary = path + ".tmp";
      try
        {
          collective_write(comm, [&]() {
            if (!has_nodes)
              return;
            try
              {
                writer.write_hdf5_parallel(filter, temporary, writers);
              }
            catch (const ExceptionBase &e)
              {
                // deal.II's AssertThrow on an HDF5 status (HDF5 has printed
                // its error stack to stderr). The first sentence says what
                // failed; the rest of ExcIO's text is generic advice.
                std::ostringstream info;
                e.print_info(info);
                std::string reason = Utilities::trim(info.str());
                reason = reason.substr(0, reason.find_first_of(".\n"));
                throw OutputError("HDF5 could not write " + temporary + ": " +
                                  reason);
              }
          });
        }
      catch (...)
        {
          if (writers != MPI_COMM_NULL)
            MPI_Comm_free(&writers);
          throw;
        }
      if (writers != MPI_COMM_NULL)
        MPI_Comm_free(&writers);

      collective_write(comm, [&]() {
        if (rank == 0 && std::rename(temporary.c_str(), path.c_str()) != 0)
          throw OutputError("cannot rename " + temporary + " to " + path);
      });

      // The entry that DataOutInterface::create_xdmf_entry would make, but
      // that one takes the field names from rank 0's own patches and its
      // cell count is wrong on a rank without patches. The XDMF file refers
      // to the final name, relative to its own folder.
      const std::uint64_t n_nodes =
        Utilities::MPI::sum<std::uint64_t>(filter.n_nodes(), comm);
      const std::uint64_t n_cells =
        Utilities::MPI::sum<std::uint64_t>(has_nodes ? filter.n_cells() : 0,
                                           comm);
      std::vector<std::pair<std::string, unsigned int>> fields;
      for (unsigned int i = 0; has_nodes && i < filter.n_data_sets(); ++i)
        fields.emplace_back(filter.get_data_set_name(i),
                            filter.get_data_set_dim(i));
      const unsigned int n_ranks = Utilities::MPI::n_mpi_processes(comm);
      const unsigned int first_rank =
        Utilities::MPI::min(has_nodes ? rank : n_ranks, comm);
      fields = Utilities::MPI::broadcast(comm, fields, first_rank);
      XDMFEntry entry(name, name, time, n_nodes, n_cells, patch_dim, spacedim);
      for (const auto &[field, components] : fields)
        entry.add_attribute(field, components);
      return entry;
    }

    void
    write_xdmf_record(const std::string                               &path,
                      const std::vector<std::pair<double, XDMFEntry>> &entries,
                      const ReferenceCell                             &cell,
                      MPI_Comm                                         comm)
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
          for (const auto &[time, entry] : entries)
            {
              // XDMFEntry prints the time with 6 digits, which would merge
              // frames of a long run with a short output interval; this
              // writes it with the 12 of statistics.csv.
              std::string       content = entry.get_xdmf_content(3, cell);
              const std::string tag     = "<Time Value=\"";
              const auto        begin   = content.find(tag);
              if (begin != std::string::npos)
                {
                  const auto end = content.find('"', begin + tag.size());
                  std::ostringstream value;
                  value << std::setprecision(12) << time;
                  content.replace(begin + tag.size(),
                                  end - begin - tag.size(),
                                  value.str());
                }
              out << content;
            }
          out << "    </Grid>\n"
              << "  </Domain>\n"
              << "</Xdmf>\n";
        });
      });
    }

#define IMPM_INSTANTIATE(patch_dim, spacedim)                 \
  template XDMFEntry write_frame<patch_dim, spacedim>(         \
    const DataOutInterface<patch_dim, spacedim> &,             \
    const std::string &,                                       \
    const std::string &,                                       \
    const double,                                              \
    MPI_Comm);
    IMPM_INSTANTIATE(0, 1)
    IMPM_INSTANTIATE(0, 2)
    IMPM_INSTANTIATE(0, 3)
    IMPM_INSTANTIATE(1, 1)
    IMPM_INSTANTIATE(2, 2)
    IMPM_INSTANTIATE(3, 3)
#undef IMPM_INSTANTIATE
  } // namespace HDF5
} // namespace impm
