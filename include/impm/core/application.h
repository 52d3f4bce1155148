#pragma once

#include <mpi.h>
#include <ostream>
#include <string>
#include <vector>

namespace impm
{
  /**
   * The `impm` command line of doc/command_line.md:
   *
   *   impm PARAMETER_FILE [--set 'Subsection/Name=value']...
   * [--output-directory DIR] impm --print-parameters impm --version
   *
   * Runs everything and returns the exit status (0 success, 1 bad input,
   * 2 run failed, 3 output not written). Progress goes to @p out, errors to
   * @p err, both on rank 0 only. MPI must be initialized.
   */
  int
  run_application(const std::vector<std::string> &arguments,
                  MPI_Comm                        communicator,
                  std::ostream                   &out,
                  std::ostream                   &err);
} // namespace impm
