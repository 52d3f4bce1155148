#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/particles/material_points.h>

#include <cstdint>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * Checkpoint and restart (subsection Checkpoint, doc/checkpoint.md): the
   * file format, the rotation and the atomic rename. What is in a
   * checkpoint is up to the components, each of which saves and loads its
   * own entries (save(SavedState &), load(const SavedState &)); this class
   * knows none of them.
   *
   * A checkpoint is the folder `checkpoint/` in the output directory:
   * - `triangulation*`: the p4est forest with, attached to the cells, the
   *   material points (ParticleHandler::prepare_for_serialization()) and the
   *   cell fields, so that a run resumes on any number of ranks;
   * - `state.txt` (rank 0): the SavedState with the particle handler's own
   *   counters, in `name count values` lines written with 17 digits;
   * - `manifest.txt` (rank 0, written last): the size and CRC-32 of each
   *   file, which resume checks before any library reads one.
   *
   * It is written to `checkpoint.tmp/` and renamed; the previous one is kept
   * as `checkpoint.prev/`, so a crash while writing loses nothing.
   */
  template <int dim>
  class Checkpoint
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    /// Reads subsection Checkpoint; InputError for Dimension = 1.
    void
    parse_parameters(ParameterHandler &prm);

    /// Checkpoint/Interval: a checkpoint every this many steps (0: off).
    unsigned int interval = 0;
    /// Checkpoint/Resume.
    bool resume = false;

    /// What a checkpoint holds beside the forest and the points.
    struct Contents
    {
      SavedState state;
      /// Cell fields by active cell index.
      std::vector<std::vector<double>> cell_fields;
    };

    /// Writes @p contents with the present forest and points to the
    /// folder checkpoint/ of @p directory (collective). OutputError when it
    /// cannot.
    void
    write(const Contents      &contents,
          BackgroundGrid<dim> &grid,
          MaterialPoints<dim> &points,
          const std::string   &directory);

    /// The state of the newest intact checkpoint of @p directory
    /// (collective): rank 0 checks each folder's files against its
    /// manifest.txt first, and says on stderr which file of a newer one is
    /// damaged when it falls back to checkpoint.prev. InputError, naming
    /// each folder and what is wrong with it, when none is intact.
    SavedState
    read_state(const std::string &directory, MPI_Comm communicator);

    /// Reads the forest of the checkpoint read_state() found into @p grid
    /// (on the coarse box), with the points and @p n_cell_fields cell
    /// fields, which are returned with their ghost values.
    std::vector<std::vector<double>>
    load_forest(BackgroundGrid<dim> &grid,
                MaterialPoints<dim> &points,
                CellTable<dim>      &cells,
                const SavedState    &state,
                const unsigned int   n_cell_fields);

    /// The folder the run resumed from ("" if it did not).
    std::string resumed_from;
    /// On rank 0, the newer checkpoints read_state() passed over, each as
    /// "folder: what is wrong" (empty if it used the newest).
    std::vector<std::string> skipped;
    /// Size (bytes) and wall time (s) of the last checkpoint written.
    std::uintmax_t last_size       = 0;
    double         last_write_time = 0;
    unsigned int   n_written       = 0;
  };
} // namespace impm
