#pragma once

#include <deal.II/base/mpi.h>

#include <impm/checkpoint/saved_state.h>

#include <set>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * statistics.csv: one header line, one row per output time (doc/output.md).
   * Rank 0 keeps the rows and rewrites the file whole at each row, so the
   * file on disk is always complete.
   */
  class StatisticsFile
  {
  public:
    StatisticsFile(const std::string              &path,
                   const std::vector<std::string> &columns,
                   MPI_Comm                        comm);
    /**
     * Appends a row and rewrites the file. A value that is not finite is
     * written as nan; returns the columns that are so for the first time
     * in this run, for the run to say so.
     */
    std::vector<std::string>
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
    std::set<unsigned int>           reported_undefined;
  };
} // namespace impm
