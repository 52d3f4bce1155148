#pragma once

#include <deal.II/base/data_out_base.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/free_surface/level_set.h>
#include <impm/particles/material_points.h>

#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// `Postprocess/Output format`.
  enum class OutputFormat
  {
    vtu,  ///< VTU pieces per rank with PVD records
    hdf5, ///< one parallel HDF5 file per frame with XDMF records
    none  ///< statistics.csv only
  };

  /// The parameter value of @p format: vtu, hdf5, none.
  std::string
  output_format_name(const OutputFormat format);

  /**
   * Writes @p path whole or not at all: the content goes to a temporary file
   * that is renamed onto @p path. Throws OutputError on failure (this rank).
   */
  void
  write_file_atomically(const std::string                         &path,
                        const std::function<void(std::ostream &)> &writer);

  /**
   * statistics.csv: one header line, one row per output time (INTERFACE.md).
   * Rank 0 keeps the rows and rewrites the file whole at each row, so the
   * file on disk is always complete.
   */
  class StatisticsFile
  {
  public:
    StatisticsFile(const std::string              &path,
                   const std::vector<std::string> &columns,
                   MPI_Comm                        comm);
    void
    add_row(const std::vector<double> &values);
    const std::vector<std::string> &
    columns() const
    {
      return column_names;
    }
    const std::vector<std::vector<double>> &
    rows() const
    {
      return table;
    }
    /// Replaces the rows and rewrites the file (a resumed run keeps the
    /// rows up to its checkpoint).
    void
    set_rows(const std::vector<std::vector<double>> &rows);

    /// The columns and the rows so far, as the entries statistics/columns,
    /// statistics/n_rows and statistics/rows (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    /// The rows save() wrote, and the file rewritten with them (a resumed
    /// run keeps the rows up to its checkpoint and drops those the
    /// interrupted run wrote after it). InputError when the checkpoint has
    /// other columns (another List of postprocessors).
    void
    load(const SavedState &state);

  private:
    void
    write() const;

    std::string                      path;
    std::vector<std::string>         column_names;
    std::vector<std::vector<double>> table;
    MPI_Comm                         communicator;
  };

  /**
   * Output of the material points and the grid for ParaView, in one of two
   * formats (Postprocess/Output format):
   * - vtu: particles_NNNNN.pvtu / grid_NNNNN.pvtu (one .vtu piece per rank)
   *   with the PVD time-series records particles.pvd / grid.pvd;
   * - hdf5: particles_NNNNN.h5 / grid_NNNNN.h5 (one file for all ranks,
   *   written with parallel HDF5) with the XDMF time-series records
   *   particles.xdmf / grid.xdmf.
   * Every file is written whole or not at all; a failure on any rank is an
   * OutputError on all.
   */
  template <int dim>
  class OutputWriter
  {
  public:
    /// @p format is vtu or hdf5.
    OutputWriter(const std::string &directory,
                 MPI_Comm           comm,
                 const OutputFormat format = OutputFormat::vtu);

    /// Fluids also pass the level set and the cell pressure, written as
    /// the grid's cell fields pressure, level_set and cell_type.
    void
    write(const double               time,
          const BackgroundGrid<dim> &grid,
          const MaterialPoints<dim> &points,
          const ExplicitMPM<dim>    &mpm,
          const LevelSet<dim>       *level_set = nullptr,
          const std::vector<double> *pressure  = nullptr);

    /// The frame counter, the PVD records (vtu) and the XDMF entries (hdf5)
    /// of the frames so far, as the entries output/... (doc/checkpoint.md),
    /// so that a resumed run numbers its frames on and its particles.pvd /
    /// grid.pvd or particles.xdmf / grid.xdmf list every frame, those
    /// before the checkpoint too.
    void
    save(SavedState &state) const;
    /// Restores what save() wrote; the records are rewritten at the next
    /// output.
    void
    load(const SavedState &state);

  private:
    void
    write_particles(const double               time,
                    const std::string         &base,
                    const MaterialPoints<dim> &points);
    void
    write_grid(const double               time,
               const std::string         &base,
               const BackgroundGrid<dim> &grid,
               const ExplicitMPM<dim>    &mpm,
               const LevelSet<dim>       *level_set,
               const std::vector<double> *pressure);

    std::string                                 directory;
    MPI_Comm                                    communicator;
    OutputFormat                                format;
    unsigned int                                counter = 0;
    std::vector<std::pair<double, std::string>> particle_records, grid_records;
    /// The frames so far (time, entry) of particles.xdmf and grid.xdmf
    /// (hdf5 format).
    std::vector<std::pair<double, XDMFEntry>> particle_entries, grid_entries;
  };
} // namespace impm
