#pragma once

#include <deal.II/base/mpi.h>

#include <string>

namespace impm
{
  /**
   * Runs @p check on every rank and, when it threw an E on any of them,
   * throws E with the message of the lowest such rank on all ranks. A check
   * of rank-local data (the points a rank seeds, the cells it owns) then
   * stops every rank at the same place instead of leaving the others in
   * the next collective call. Collective; for set-up checks, not per step.
   */
  template <class E, class F>
  void
  collective_check(MPI_Comm communicator, const F &check)
  {
    std::string error;
    try
      {
        check();
      }
    catch (const E &e)
      {
        error = e.what();
        if (error.empty())
          error = "unknown error";
      }
    for (const std::string &e :
         dealii::Utilities::MPI::all_gather(communicator, error))
      if (!e.empty())
        throw E(e);
  }
} // namespace impm
