#pragma once

#include <deal.II/base/data_out_base.h>

#include <impm/postprocess/hdf5_writer.h>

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
    /// @p format is vtu or hdf5; a grid frame is written with every
    /// @p outputs_per_grid_frame-th output (the first included; 0: none);
    /// the particle frames hold the point fields @p point_fields.
    OutputWriter(const std::string               &directory,
                 MPI_Comm                         comm,
                 const OutputFormat               format = OutputFormat::vtu,
                 const unsigned int               outputs_per_grid_frame = 1,
                 const VTU::PointFieldSelection  &point_fields =
                   VTU::default_point_fields());

    /// True when the next write() is to write a grid frame: with every
    /// outputs_per_grid_frame-th output, and with a @p last state's (the
    /// end time, a failed or stopped run), unless there are none.
    bool
    writes_grid_frame(const bool last) const
    {
      return outputs_per_grid_frame > 0 &&
             (last || counter % outputs_per_grid_frame == 0);
    }

    /// Fluids also pass the level set and the cell pressure, written as
    /// the grid's cell fields pressure, level_set and cell_type. The grid
    /// frame is written when @p with_grid (writes_grid_frame()).
    void
    write(const double               time,
          const BackgroundGrid<dim> &grid,
          const MaterialPoints<dim> &points,
          const ExplicitMPM<dim>    &mpm,
          const LevelSet<dim>       *level_set,
          const std::vector<double> *pressure,
          const bool                 with_grid);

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
    /// The grid frame's piece of the cells @p shown (active cell indices);
    /// @p mass is the ghosted nodal mass. For @p one_file (HDF5) every
    /// vertex is written by one rank only (collective).
    HDF5::Piece
    grid_piece(const BackgroundGrid<dim>               &grid,
               const ExplicitMPM<dim>                  &mpm,
               const typename ExplicitMPM<dim>::Vector &mass,
               const std::vector<unsigned int>         &shown,
               const LevelSet<dim>                     *level_set,
               const std::vector<double>               *pressure,
               const bool                               one_file) const;

    std::string                                 directory;
    MPI_Comm                                    communicator;
    OutputFormat                                format;
    unsigned int                                outputs_per_grid_frame;
    VTU::PointFieldSelection                    point_fields;
    unsigned int                                counter = 0;
    std::vector<std::pair<double, std::string>> particle_records, grid_records;
    /// The frames so far of particles.xdmf and grid.xdmf (hdf5 format).
    std::vector<HDF5::Frame> particle_frames, grid_frames;
  };
} // namespace impm
