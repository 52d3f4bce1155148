#pragma once

#include <deal.II/base/mpi.h>

#include <functional>
#include <ostream>
#include <string>

namespace impm
{
  using namespace dealii;

  /**
   * Writes @p path whole or not at all: the content goes to a temporary file
   * that is renamed onto @p path. Throws OutputError on failure (this rank).
   */
  void
  write_file_atomically(const std::string                         &path,
                        const std::function<void(std::ostream &)> &writer);

  /// Runs @p writer on this rank and turns a failure (OutputError) on any
  /// rank into an OutputError on all, so that no rank waits forever on
  /// another.
  void
  collective_write(MPI_Comm comm, const std::function<void()> &writer);
} // namespace impm
