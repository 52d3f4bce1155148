// A failure on one rank (doc/adaptivity_and_parallel.md, "A failure on one
// rank"): the ranks that caught an exception call all_ranks_arrive() before
// they report it. On two ranks, on a duplicate of MPI_COMM_WORLD:
// 1. both ranks arrive at once: true on both (an input error or a run
//    failure, found on all ranks alike, is reported once by rank 0, as
//    before);
// 2. rank 1 arrives 0.3 s after rank 0, within rank 0's patience of 10 s:
//    true on both (ranks that fail in the same step at different times);
// 3. rank 1 alone, with a patience of 0.5 s, while rank 0 is elsewhere (here
//    it waits for rank 1's message; in a run it waits in a collective call
//    of the step): false on rank 1, after at least the patience and long
//    before rank 0's 10 s; the application then prints the rank's message
//    and aborts the run. Rank 0 joins the pending barrier afterwards, which
//    completes it on both.
// The times are bounds, not measurements: 0.5 s <= waited < 5 s.
#include <impm/core/failure_agreement.h>

#include <chrono>
#include <thread>

#include "tests.h"

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  const unsigned int rank = Utilities::MPI::this_mpi_process(MPI_COMM_WORLD);
  MPI_Comm           comm;
  MPI_Comm_dup(MPI_COMM_WORLD, &comm);
  using clock = std::chrono::steady_clock;
  const auto seconds_since = [](const clock::time_point start) {
    return std::chrono::duration<double>(clock::now() - start).count();
  };

  MPI_Request pending;
  const bool  at_once = impm::all_ranks_arrive(comm, 10, pending);
  deallog << "both ranks at once: true on both: "
          << yes_no(Utilities::MPI::min(at_once ? 1 : 0, MPI_COMM_WORLD) == 1)
          << std::endl;

  if (rank == 1)
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const bool late = impm::all_ranks_arrive(comm, 10, pending);
  deallog << "rank 1 0.3 s late, patience 10 s: true on both: "
          << yes_no(Utilities::MPI::min(late ? 1 : 0, MPI_COMM_WORLD) == 1)
          << std::endl;

  double result[2] = {0, 0}; // arrived, waited
  if (rank == 1)
    {
      const auto start   = clock::now();
      const bool arrived = impm::all_ranks_arrive(comm, 0.5, pending);
      result[0]          = arrived ? 1 : 0;
      result[1]          = seconds_since(start);
      MPI_Send(result, 2, MPI_DOUBLE, 0, 0, MPI_COMM_WORLD);
      MPI_Wait(&pending, MPI_STATUS_IGNORE);
    }
  else if (rank == 0)
    {
      MPI_Recv(result, 2, MPI_DOUBLE, 1, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      deallog << "rank 1 alone, patience 0.5 s: arrived " << yes_no(result[0] == 1)
              << ", 0.5 s <= waited < 5 s: "
              << yes_no(result[1] >= 0.5 && result[1] < 5) << std::endl;
      MPI_Ibarrier(comm, &pending);
      MPI_Wait(&pending, MPI_STATUS_IGNORE);
    }
  deallog << "both ranks past the pending barrier: "
          << yes_no(Utilities::MPI::sum(1u, MPI_COMM_WORLD) == 2) << std::endl;
  MPI_Comm_free(&comm);
}
