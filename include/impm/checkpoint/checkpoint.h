#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/point.h>
#include <deal.II/base/types.h>

#include <deal.II/particles/property_pool.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  template <int dim>
  class Simulator;

  /**
   * Checkpoint and restart (subsection Checkpoint, doc/checkpoint.md).
   *
   * A checkpoint is the folder `checkpoint/` in the output directory:
   * - `triangulation*`: the p4est forest with, attached to the cells, the
   *   material points (ParticleHandler::prepare_for_serialization()) and the
   *   cell fields of iMPM (pressure, level set, cell type), so that a run
   *   resumes on any number of ranks;
   * - `state.txt` (rank 0): every scalar the time loop carries from step to
   *   step (time, step, dt, ExplicitMPM::previous_dt, the largest
   *   acceleration of iMPM, the step counters of the advected surface, the
   *   summary counters, the next output time), the postprocessors' state,
   *   the statistics rows and the output frame records, in `name count
   *   values` lines written with 17 digits, so that they read back exactly.
   *
   * It is written to `checkpoint.tmp/` and renamed; the previous one is kept
   * as `checkpoint.prev/`, so a crash while writing loses nothing.
   *
   * When checkpoints are on, the state at the start of each step is kept in
   * memory (snapshot()); a step that fails (RunFailure) may already have
   * moved the points, so write_failure() puts that state back and writes it.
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

    /// Replaces create_triangulation() and seed() of Simulator::setup():
    /// reads the newest complete checkpoint of the output directory into
    /// @p sim (grid with dofs, points, cell fields, scalars). InputError when
    /// there is none or it is of another Dimension, Method or grid.
    void
    load(Simulator<dim> &sim);
    /// The rest of the state, once the statistics file, the output writer
    /// and the postprocessors exist.
    void
    finish_load(Simulator<dim> &sim);

    /// Writes a checkpoint of the present state (collective).
    void
    write(Simulator<dim> &sim);

    /// Keeps the state at the start of a step in memory.
    void
    snapshot(const Simulator<dim> &sim);
    /// After a RunFailure: puts the last snapshot back into @p sim and
    /// writes it; returns false (and writes nothing) without a snapshot.
    bool
    write_failure(Simulator<dim> &sim);

    /// The folder the run resumed from ("" if it did not).
    std::string resumed_from;
    /// Size (bytes) and wall time (s) of the last checkpoint written.
    std::uintmax_t last_size       = 0;
    double         last_write_time = 0;
    unsigned int   n_written       = 0;

  private:
    /// Numbers and strings by name: the scalar part of a checkpoint.
    struct State
    {
      std::map<std::string, std::vector<double>> numbers;
      std::map<std::string, std::string>         strings;
      /// Cell fields by active cell index (pressure, phi, type of iMPM).
      std::vector<std::vector<double>> cell_fields;
    };

    State
    collect(const Simulator<dim> &sim) const;
    void
    apply(const State &state, Simulator<dim> &sim) const;
    /// Writes @p state with the present triangulation and points.
    void
    write_state(const State &state, Simulator<dim> &sim);

    static std::string
    serialize(const State &state);
    static State
    deserialize(const std::string &text, const std::string &file);

    /// The failure snapshot: state and the locally owned points.
    bool                               have_snapshot = false;
    State                              snapshot_state;
    std::vector<unsigned int>          snapshot_cells;
    std::vector<types::particle_index> snapshot_ids;
    std::vector<double>                snapshot_data;

    /// What load() read and finish_load() applies.
    State loaded;
  };
} // namespace impm
