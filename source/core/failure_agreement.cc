#include <impm/core/failure_agreement.h>

#include <chrono>
#include <thread>

namespace impm
{
  bool
  all_ranks_arrive(MPI_Comm     communicator,
                   const double patience,
                   MPI_Request &pending)
  {
    MPI_Ibarrier(communicator, &pending);
    const auto start = std::chrono::steady_clock::now();
    while (true)
      {
        int done = 0;
        MPI_Test(&pending, &done, MPI_STATUS_IGNORE);
        if (done)
          return true;
        const std::chrono::duration<double> waited =
          std::chrono::steady_clock::now() - start;
        if (waited.count() > patience)
          return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
  }
} // namespace impm
