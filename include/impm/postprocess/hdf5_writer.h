#pragma once

#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>

#include <deal.II/grid/reference_cell.h>

#include <string>
#include <utility>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// The HDF5 frames and their XDMF record (doc/output.md, "HDF5 files").
  namespace HDF5
  {
    /// Writes the patches of @p writer to DIRECTORY/BASE.h5 with parallel
    /// HDF5 (one file for all ranks) and returns the XDMF entry of that
    /// frame (valid on rank 0). HDF5 writes in place, so the file is
    /// written under a temporary name that rank 0 renames once every rank
    /// is done: a crash mid-write never leaves a partial BASE.h5. A frame
    /// without any patch (no material point left) has no file, and its
    /// entry is invalid, which XDMFEntry::get_xdmf_content skips.
    template <int patch_dim, int spacedim>
    XDMFEntry
    write_frame(const DataOutInterface<patch_dim, spacedim> &writer,
                const std::string                           &directory,
                const std::string                           &base,
                const double                                 time,
                MPI_Comm                                     comm);

    /// The time-series record of the frames in @p entries, as
    /// DataOutInterface::write_xdmf_file writes it. That function takes the
    /// cell kind from the first local patch, which rank 0 need not have (no
    /// material point in its part of the domain), and it writes in place;
    /// here rank 0 writes the file whole or not at all.
    void
    write_xdmf_record(const std::string                               &path,
                      const std::vector<std::pair<double, XDMFEntry>> &entries,
                      const ReferenceCell                             &cell,
                      MPI_Comm                                         comm);
  } // namespace HDF5
} // namespace impm
