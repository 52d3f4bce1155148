#pragma once

#include <deal.II/base/mpi.h>

namespace impm
{
  /**
   * Whether every rank of @p communicator has called this function within
   * @p patience seconds of this rank's call: the ranks that caught an
   * exception call it before they report it (doc/adaptivity_and_parallel.md,
   * "A failure on one rank"). A run failure or an input error is found on
   * all ranks alike, and they all arrive at once; an exception on one rank
   * only leaves the others in the run's next collective call, where they
   * would wait forever, and then this returns false on that rank: it must
   * say so itself and abort the run.
   *
   * @p communicator is used for nothing else (a duplicate of the run's): its
   * barrier cannot match one of the run. When false is returned the barrier
   * is still pending in @p pending; a caller that goes on (a test) completes
   * it with MPI_Wait once the others have called this function.
   */
  bool
  all_ranks_arrive(MPI_Comm     communicator,
                   const double patience,
                   MPI_Request &pending);
} // namespace impm
